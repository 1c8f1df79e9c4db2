#pragma once
/// @file text_table.h
/// @brief (hw-internal) A whitespace-separated text file split into numbered lines and fields, with
/// checked conversions whose errors are DatasetErrors "file:line:col: expected ..., got '...'".
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace rolab::hw::detail {

struct Field {
  std::string_view text;
  std::size_t column = 0;  ///< 1-based byte column of the first character
};

struct Line {
  std::size_t number = 0;      ///< 1-based line number in the file
  std::size_t end_column = 0;  ///< column just past the last non-blank character
  std::vector<Field> fields;
};

/// The non-blank, non-comment lines of one file. Lines whose first non-blank character is '#' and
/// blank lines are skipped; a trailing '\r' (CRLF files) is ignored; fields are split on spaces
/// and tabs.
class TextTable {
 public:
  /// Reads `file`; throws DatasetError "file: cannot open" when it cannot be read.
  static TextTable read(const std::filesystem::path& file);
  /// Splits `contents` as if it were the file `name` (used by read() and by tests).
  static TextTable parse(std::string name, std::string contents);

  TextTable(const TextTable&) = delete;
  TextTable& operator=(const TextTable&) = delete;
  TextTable(TextTable&&) = default;
  TextTable& operator=(TextTable&&) = default;

  const std::string& name() const { return name_; }
  const std::vector<Line>& lines() const { return lines_; }

  /// Throws "name:line:col: expected <what>, got '<text>'".
  [[noreturn]] void fail(const Line& line, const Field& field, std::string_view what) const;
  /// Throws "name:line:col: expected <what>, got end of line" at line.end_column.
  [[noreturn]] void failAtEnd(const Line& line, std::string_view what) const;

  /// Checks min_fields <= line.fields.size() <= max_fields. `names` holds one name per field
  /// (max_fields of them), used to say which field is missing.
  void expectFields(const Line& line, std::size_t min_fields, std::size_t max_fields,
                    const std::vector<std::string_view>& names) const;

  /// Field i as a finite double; `what` names it ("time [s]").
  double number(const Line& line, std::size_t i, std::string_view what) const;
  /// Field i as a finite double >= 0.
  double nonNegative(const Line& line, std::size_t i, std::string_view what) const;
  /// Field i as an integer in [0, 2^32). Written as an integer or an integral decimal ("2.0").
  std::uint32_t id(const Line& line, std::size_t i, std::string_view what) const;

 private:
  TextTable() = default;
  std::string name_;
  std::string contents_;  // the fields are views into this buffer
  std::vector<Line> lines_;
};

}  // namespace rolab::hw::detail
