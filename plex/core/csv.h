// CSV, the one implementation of the project (results tables, metrics.csv, episode lists,
// `envs check --csv`): RFC 4180 quoting, a writer that builds a whole file and writes it
// atomically, and a reader that names the file and line of a malformed row. No torch here.
//
// Written files: fields joined by ',', records ended by '\n'; a field is quoted ("...", inner
// quotes doubled) only when it holds a comma, a quote or a line break, so plain fields are
// written byte for byte as given. A record of one empty field is written as "" (a bare empty
// line would read back as no record).
#pragma once

#include <initializer_list>
#include <string>
#include <type_traits>
#include <vector>

namespace plex {

// One field, quoted when it holds ',', '"', '\n' or '\r'.
std::string CsvQuote(const std::string& field);
// One record: the quoted fields joined by ',' and a trailing '\n'.
std::string CsvRecord(const std::vector<std::string>& fields);

// How a floating-point cell is written (there is no default: each writer states its own).
struct NumberFormat {
  enum class Kind { kGeneral, kFixed };
  Kind kind;
  int digits;
  // printf's %.<n>g; General(6) is also what `std::ostream << double` writes
  static NumberFormat General(int significant = 6) { return {Kind::kGeneral, significant}; }
  // printf's %.<n>f
  static NumberFormat Fixed(int decimals) { return {Kind::kFixed, decimals}; }
};
// `v` as printf writes it in format `f` ("nan", "inf", "-inf" for the non-finite).
std::string FormatDouble(double v, NumberFormat f);

// One cell: text as is, whole numbers in decimal, bool as 1 / 0, a floating-point number
// only together with its format (CsvCell(x, NumberFormat::General())).
class CsvCell {
 public:
  CsvCell(std::string text) : text_(std::move(text)) {}  // NOLINT: implicit on purpose
  CsvCell(const char* text) : text_(text) {}             // NOLINT
  template <class T,
            std::enable_if_t<std::is_integral_v<T> && !std::is_same_v<T, bool> && !std::is_same_v<T, char>, int> = 0>
  CsvCell(T v) : text_(std::to_string(v)) {}  // NOLINT
  CsvCell(bool v) : text_(v ? "1" : "0") {}   // NOLINT
  CsvCell(double v, NumberFormat f) : text_(FormatDouble(v, f)) {}
  CsvCell(double) = delete;  // say how: CsvCell(v, NumberFormat::...)
  const std::string& text() const { return text_; }

 private:
  std::string text_;
};

// A whole CSV file in memory: a header, then rows of exactly as many cells.
class CsvWriter {
 public:
  // UserError on an empty header.
  explicit CsvWriter(const std::vector<std::string>& header);
  // UserError naming the row (and its first cell) when its cell count is not the header's.
  void Row(std::initializer_list<CsvCell> cells);
  void Row(const std::vector<std::string>& cells);

  int rows() const { return rows_; }
  const std::string& text() const { return text_; }
  // The text so far to `path`, atomically (WriteFileAtomic: a temporary, then a rename).
  void Write(const std::string& path) const;

 private:
  void Check(size_t cells, const std::string& first) const;

  size_t columns_;
  std::string text_;
  int rows_ = 0;
};

// What ParseCsv reads: the header (first record) and the rest, each with the line it starts on.
struct CsvTable {
  std::string source;               // the file, for messages
  std::vector<std::string> header;  // empty without one (CsvHeader::kNone)
  std::vector<std::vector<std::string>> rows;
  std::vector<int> lines;  // 1-based line of the file where rows[i] starts

  // "<source>: line <n>": where row i is, for a caller's message about one of its cells.
  std::string Where(size_t row) const;
  // The index of header column `name`; UserError naming the file when there is none.
  size_t Column(const std::string& name) const;
};

enum class CsvHeader {
  kFirstRow,  // the first record is the header; every row must have as many cells
  kNone,      // every record is a row; rows may differ in width
};

// Parses CSV text (RFC 4180: quoted fields may hold commas, doubled quotes and line breaks;
// "\r\n" line ends are read as "\n"). Blank lines are skipped; a last record without its line
// break is kept. A quote inside an unquoted field is taken as a character. UserError naming
// `source` and the line on an unterminated quoted field, text after a closing quote, a row
// whose cell count differs from the header's (kFirstRow), or no header at all (kFirstRow).
CsvTable ParseCsv(const std::string& text, const std::string& source, CsvHeader header = CsvHeader::kFirstRow);
// ParseCsv of the file at `path` (UserError naming it when it cannot be read).
CsvTable ReadCsv(const std::string& path, CsvHeader header = CsvHeader::kFirstRow);

}  // namespace plex
