#include "hw/detail/text_table.h"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>
#include <system_error>

#include "hw/dataset.h"

namespace rolab::hw::detail {

namespace {

bool isBlank(char c) { return c == ' ' || c == '\t'; }

std::string location(const std::string& name, const Line& line, std::size_t column) {
  return name + ":" + std::to_string(line.number) + ":" + std::to_string(column) + ": ";
}

// from_chars rather than strtod: it does not depend on the C locale (a German locale would read
// "3858.062" as 3858) and it reports exactly how much of the field it consumed.
bool parseDouble(std::string_view text, double& out) {
  std::string_view digits = text;
  // from_chars refuses a leading '+', which other writers may emit; "+-1" must still fail.
  if (!digits.empty() && digits.front() == '+') {
    digits.remove_prefix(1);
    if (!digits.empty() && digits.front() == '-') return false;
  }
  const char* first = digits.data();
  const char* last = first + digits.size();
  const auto [ptr, ec] = std::from_chars(first, last, out);
  return ec == std::errc() && ptr == last && first != last;
}

}  // namespace

TextTable TextTable::read(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw DatasetError(file.string() + ": cannot open");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw DatasetError(file.string() + ": read error");
  return parse(file.string(), std::move(buffer).str());
}

TextTable TextTable::parse(std::string name, std::string contents) {
  TextTable table;
  table.name_ = std::move(name);
  table.contents_ = std::move(contents);
  const std::string_view all(table.contents_);
  std::size_t line_number = 0;
  std::size_t start = 0;
  while (start < all.size()) {
    std::size_t end = all.find('\n', start);
    if (end == std::string_view::npos) end = all.size();
    std::string_view text = all.substr(start, end - start);
    start = end + 1;
    ++line_number;
    if (!text.empty() && text.back() == '\r') text.remove_suffix(1);

    Line line;
    line.number = line_number;
    std::size_t i = 0;
    while (i < text.size()) {
      while (i < text.size() && isBlank(text[i])) ++i;
      if (i == text.size()) break;
      const std::size_t field_start = i;
      while (i < text.size() && !isBlank(text[i])) ++i;
      line.fields.push_back({text.substr(field_start, i - field_start), field_start + 1});
      line.end_column = i + 1;
    }
    if (line.fields.empty() || line.fields.front().text.front() == '#') continue;
    table.lines_.push_back(std::move(line));
  }
  return table;
}

void TextTable::fail(const Line& line, const Field& field, std::string_view what) const {
  throw DatasetError(location(name_, line, field.column) + "expected " + std::string(what) +
                     ", got '" + std::string(field.text) + "'");
}

void TextTable::failAtEnd(const Line& line, std::string_view what) const {
  throw DatasetError(location(name_, line, line.end_column) + "expected " + std::string(what) +
                     ", got end of line");
}

void TextTable::expectFields(const Line& line, std::size_t min_fields, std::size_t max_fields,
                             const std::vector<std::string_view>& names) const {
  const std::size_t n = line.fields.size();
  if (n < min_fields) {
    std::string what = std::string(names.at(n)) + " (field " + std::to_string(n + 1) + " of " +
                       std::to_string(max_fields) + ")";
    failAtEnd(line, what);
  }
  if (n > max_fields) {
    std::string all_names;
    for (std::size_t i = 0; i < max_fields; ++i) {
      if (i > 0) all_names += ' ';
      all_names += names.at(i);
    }
    fail(line, line.fields[max_fields],
         "end of line after " + std::to_string(max_fields) + " fields (" + all_names + ")");
  }
}

double TextTable::number(const Line& line, std::size_t i, std::string_view what) const {
  const Field& field = line.fields.at(i);
  double value = 0.0;
  if (!parseDouble(field.text, value)) fail(line, field, "a number for " + std::string(what));
  if (!std::isfinite(value)) fail(line, field, "a finite number for " + std::string(what));
  return value;
}

double TextTable::nonNegative(const Line& line, std::size_t i, std::string_view what) const {
  const double value = number(line, i, what);
  if (value < 0.0) fail(line, line.fields.at(i), "a non-negative " + std::string(what));
  return value;
}

std::uint32_t TextTable::id(const Line& line, std::size_t i, std::string_view what) const {
  const Field& field = line.fields.at(i);
  double value = 0.0;
  // Ids go through the double parser so that tools writing every column as floating point
  // ("2.000000e+00") still load, while 2.5, -1 and 1e10 are refused.
  const bool ok = parseDouble(field.text, value) && std::isfinite(value) && value >= 0.0 &&
                  value <= 4294967295.0 && std::floor(value) == value;
  if (!ok) fail(line, field, "an integer id for " + std::string(what));
  return static_cast<std::uint32_t>(value);
}

}  // namespace rolab::hw::detail
