// The one reader of the project's comma-separated files (tracks, decisions): a header row names the
// columns, in any order; '#' lines and blank lines are skipped; cells are trimmed of spaces and
// tabs; CRLF line ends and a UTF-8 byte-order mark (what spreadsheets write) are accepted. No
// quoting: the contracts forbid commas inside cells. Every error is "NAME:LINE: problem".
#ifndef TRAJCAST_FORMATS_CSV_H_
#define TRAJCAST_FORMATS_CSV_H_

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace trajcast::formats {

class CsvReader {
 public:
  // `columns`: every column the contract knows, the first `required` of them mandatory. `text` and
  // `columns` must outlive the reader; `name` is used in messages only.
  CsvReader(std::string_view text, std::string name, std::vector<std::string_view> columns, size_t required);

  // Advances to the next data row (reading the header first); false at the end. Throws on a bad
  // header (unknown, duplicate or missing column) or a row with the wrong number of fields, and
  // on a file without a header row.
  bool Next();

  bool Has(size_t column) const { return index_of_[column] >= 0; }  // the header names it
  std::string_view Field(size_t column) const;                     // "" when !Has(column)
  int64_t Int(size_t column) const;    // an integer, or throws naming the column
  float Float(size_t column) const;    // a finite number, or throws naming the column
  size_t line() const { return line_; }  // 1-based line of the current row
  const std::string& name() const { return name_; }
  [[noreturn]] void Fail(const std::string& what) const;  // "NAME:LINE: what"

 private:
  bool NextLine(std::string_view* out);
  void ReadHeader(std::string_view header);

  std::string_view text_;
  std::string name_;
  std::vector<std::string_view> columns_;
  size_t required_;
  std::vector<int> index_of_;
  std::vector<std::string_view> fields_;
  size_t pos_ = 0, line_ = 0, num_fields_ = 0;
  bool have_header_ = false;
};

}  // namespace trajcast::formats

#endif  // TRAJCAST_FORMATS_CSV_H_
