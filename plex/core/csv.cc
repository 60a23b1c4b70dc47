#include "plex/core/csv.h"

#include <algorithm>
#include <cstdio>

#include "plex/core/error.h"
#include "plex/core/files.h"

namespace plex {

std::string CsvQuote(const std::string& field) {
  if (field.find_first_of(",\"\n\r") == std::string::npos) return field;
  std::string out = "\"";
  for (char c : field) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

std::string CsvRecord(const std::vector<std::string>& fields) {
  if (fields.size() == 1 && fields[0].empty()) return "\"\"\n";
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i) line += ',';
    line += CsvQuote(fields[i]);
  }
  return line + "\n";
}

std::string FormatDouble(double v, NumberFormat f) {
  char buf[512];  // %.<n>f of 1e300 needs ~300 digits
  std::snprintf(buf, sizeof buf, f.kind == NumberFormat::Kind::kFixed ? "%.*f" : "%.*g", std::max(0, f.digits), v);
  return buf;
}

// --- CsvWriter ------------------------------------------------------------------------------

CsvWriter::CsvWriter(const std::vector<std::string>& header) : columns_(header.size()) {
  if (header.empty()) throw UserError("a CSV file needs at least one column");
  text_ = CsvRecord(header);
}

void CsvWriter::Check(size_t cells, const std::string& first) const {
  if (cells != columns_)
    throw UserError("CSV row " + std::to_string(rows_ + 1) + " ('" + first + "') has " + std::to_string(cells) +
                    " cells for " + std::to_string(columns_) + " columns");
}

void CsvWriter::Row(const std::vector<std::string>& cells) {
  Check(cells.size(), cells.empty() ? std::string() : cells[0]);
  text_ += CsvRecord(cells);
  ++rows_;
}

void CsvWriter::Row(std::initializer_list<CsvCell> cells) {
  std::vector<std::string> text;
  text.reserve(cells.size());
  for (const auto& c : cells) text.push_back(c.text());
  Row(text);
}

void CsvWriter::Write(const std::string& path) const { WriteFileAtomic(path, text_); }

// --- reading --------------------------------------------------------------------------------

std::string CsvTable::Where(size_t row) const {
  return source + ": line " + std::to_string(row < lines.size() ? lines[row] : 0);
}

size_t CsvTable::Column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  if (it == header.end()) throw UserError(source + ": no column '" + name + "' in the header");
  return static_cast<size_t>(it - header.begin());
}

CsvTable ParseCsv(const std::string& text, const std::string& source, CsvHeader header) {
  CsvTable t;
  t.source = source;
  int line = 1;
  size_t i = 0;
  const size_t n = text.size();
  bool have_header = false;
  auto fail = [&](int at, const std::string& what) {
    throw UserError(source + ": line " + std::to_string(at) + ": " + what);
  };
  while (i < n) {
    const int start_line = line;
    if (text[i] == '\n' || (text[i] == '\r' && i + 1 < n && text[i + 1] == '\n')) {  // a blank line
      i += text[i] == '\r' ? 2 : 1;
      ++line;
      continue;
    }
    std::vector<std::string> cells;
    std::string cell;
    bool ended = false;
    while (!ended) {
      if (i < n && text[i] == '"') {  // a quoted field, up to its closing quote
        const int open_line = line;
        ++i;
        for (;;) {
          if (i >= n) fail(open_line, "a quoted field is not closed (a '\"' is missing)");
          const char c = text[i++];
          if (c == '"') {
            if (i < n && text[i] == '"') {
              cell += '"';
              ++i;
            } else {
              break;
            }
          } else {
            if (c == '\n') ++line;
            cell += c;
          }
        }
        if (i < n && text[i] != ',' && text[i] != '\n' && !(text[i] == '\r' && i + 1 < n && text[i + 1] == '\n') &&
            !(text[i] == '\r' && i + 1 == n))
          fail(line, "text after the closing quote of a field (a quote inside a field must be doubled)");
      } else {  // unquoted: up to the next comma or line end
        while (i < n && text[i] != ',' && text[i] != '\n' && !(text[i] == '\r' && (i + 1 == n || text[i + 1] == '\n')))
          cell += text[i++];
      }
      cells.push_back(std::move(cell));
      cell.clear();
      if (i >= n) {
        ended = true;  // a last record without its line break
      } else if (text[i] == ',') {
        ++i;
      } else {  // "\n" or "\r\n" (or a final "\r")
        i += text[i] == '\r' && i + 1 < n ? 2 : 1;
        ++line;
        ended = true;
      }
    }
    if (header == CsvHeader::kFirstRow && !have_header) {
      t.header = std::move(cells);
      have_header = true;
      continue;
    }
    if (header == CsvHeader::kFirstRow && cells.size() != t.header.size())
      fail(start_line, std::to_string(cells.size()) + " cells, the header has " + std::to_string(t.header.size()));
    t.rows.push_back(std::move(cells));
    t.lines.push_back(start_line);
  }
  if (header == CsvHeader::kFirstRow && !have_header) throw UserError(source + ": empty CSV file (no header line)");
  return t;
}

CsvTable ReadCsv(const std::string& path, CsvHeader header) { return ParseCsv(ReadFile(path), path, header); }

}  // namespace plex
