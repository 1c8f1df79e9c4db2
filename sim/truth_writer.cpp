#include "sim/truth_writer.h"

#include <charconv>

namespace rolab::sim {

namespace {

/// Appends rows in the dataset files' number formats.
class Rows {
 public:
  explicit Rows(const char* header) : text_(header) {}
  void time(double t) { put(t, std::chars_format::fixed, 6); }
  void value(double v) {
    text_ += ' ';
    put(v, std::chars_format::general, 9);
  }
  void integer(unsigned long v) { text_ += ' ' + std::to_string(v); }
  void end() { text_ += '\n'; }
  std::string take() { return std::move(text_); }

 private:
  void put(double v, std::chars_format format, int precision) {
    char buf[400];  // room for any finite double in fixed notation (1.8e308 has 309 digits)
    text_.append(buf, std::to_chars(buf, buf + sizeof buf, v, format, precision).ptr);
  }
  std::string text_;
};

}  // namespace

std::string rangeTruthText(const std::vector<RangeTruth>& truth) {
  Rows rows("# time sender receiver sensor true_range range los outlier\n");
  for (const RangeTruth& r : truth) {
    rows.time(r.time_s);
    rows.integer(r.from.value), rows.integer(r.to.value), rows.integer(static_cast<unsigned long>(r.sensor));
    rows.value(r.true_range_m), rows.value(r.range_m), rows.integer(r.los), rows.integer(r.outlier);
    rows.end();
  }
  return rows.take();
}

std::string beaconTruthText(const std::vector<BeaconTruthSample>& samples) {
  Rows rows("# time id x y on\n");
  for (const BeaconTruthSample& b : samples) {
    rows.time(b.time_s);
    rows.integer(b.id.value), rows.value(b.position.x()), rows.value(b.position.y()), rows.integer(b.active);
    rows.end();
  }
  return rows.take();
}

}  // namespace rolab::sim
