#include "tools/results_table.h"

#include <cmath>
#include <string>
#include <vector>

#include "core/format.h"

namespace rolab::tools {

namespace {

struct Column {
  const char* title;
  const char* key;
  const char* format;  ///< printf format of the value
  double scale;        ///< shown = value * scale
  const char* block = nullptr;  ///< the key is inside this member (nullptr: the estimator's own)
};

// "online ATE": where finish() revised the trajectory (a smoother, smooth_trajectory, a
// self-calibration's restart), the estimate as it ran, beside the revised one, so a table never
// shows an offline figure alone as if it were the filter's.
const Column kColumns[] = {{"ATE [m]", "ate_rmse_m", "%.3f", 1.0},
                           {"online ATE [m]", "ate_rmse_m", "%.3f", 1.0, "online"},
                           {"aligned [m]", "ate_rmse_aligned_m", "%.3f", 1.0},
                           {"beacons [m]", "beacon_rmse_m", "%.3f", 1.0},
                           {"NEES in 95%", "nees_inside_95", "%.1f %%", 100.0},
                           {"ms/step", "ms_per_step_mean", "%.3g", 1.0}};

double value(const eval::Json& m, const Column& c) {
  if (c.block == nullptr) return m.number(c.key);
  const eval::Json* b = m.find(c.block);
  return b == nullptr ? std::nan("") : b->number(c.key);
}

std::string cell(const eval::Json& m, const Column& c) {
  const double v = value(m, c);
  if (!std::isfinite(v)) return "-";
  std::string s;
  appendFormat(s, c.format, v * c.scale);
  return s;
}

}  // namespace

std::string resultsTable(const eval::Json& metrics) {
  const eval::Json* est = metrics.find("estimators");
  if (est == nullptr || est->members().empty()) return {};
  // A column is shown when some estimator has a number in it (a replay without path truth has no
  // ATE; known beacons have no beacon error).
  std::vector<const Column*> shown;
  for (const Column& c : kColumns) {
    bool any = false;
    for (const auto& [name, m] : est->members()) any = any || std::isfinite(value(m, c));
    if (any) shown.push_back(&c);
  }
  std::vector<std::vector<std::string>> rows;
  std::vector<std::string> head{"estimator"};
  for (const Column* c : shown) head.emplace_back(c->title);
  head.emplace_back("ranges used/rejected");
  rows.push_back(head);
  for (const auto& [name, m] : est->members()) {
    std::vector<std::string> row{name};
    for (const Column* c : shown) row.push_back(cell(m, *c));
    std::string ranges;
    appendFormat(ranges, "%.0f/%.0f", m.number("ranges_used"), m.number("ranges_rejected"));
    row.push_back(ranges);
    rows.push_back(row);
  }
  std::vector<std::size_t> width(head.size(), 0);
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) width[i] = std::max(width[i], r[i].size());
  }
  std::string out;
  for (const auto& r : rows) {
    for (std::size_t i = 0; i < r.size(); ++i) {
      // The name column left-aligned, numbers right-aligned, two spaces between columns.
      const std::string pad(width[i] - r[i].size(), ' ');
      out += i == 0 ? r[i] + pad : "  " + pad + r[i];
    }
    out += "\n";
  }
  const eval::Json* diags = metrics.find("diagnostics");
  if (diags != nullptr && !diags->items().empty()) {
    appendFormat(out, "%zu diagnostic%s (on stderr above, and in metrics.json)\n", diags->items().size(),
                 diags->items().size() == 1 ? "" : "s");
  }
  return out;
}

}  // namespace rolab::tools
