// The one CSV implementation (plex/core/csv.h) and the progress-line pieces
// (plex/core/progress.h): quoting round trips, number formats, the atomic write, and messages
// that name the file and line of a malformed row.
#include "plex/core/csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>

#include "plex/core/error.h"
#include "plex/core/files.h"
#include "plex/core/progress.h"
#include "tests/error_of.h"
#include "tests/temp_dir.h"

namespace plex {
namespace {

namespace fs = std::filesystem;
using testing::ErrorOf;
using testing::TempDir;

TEST(Csv, QuotesOnlyWhatNeedsIt) {
  EXPECT_EQ(CsvQuote("plain text 1.5e-05"), "plain text 1.5e-05");
  EXPECT_EQ(CsvQuote(""), "");
  EXPECT_EQ(CsvQuote("a,b"), "\"a,b\"");
  EXPECT_EQ(CsvQuote("say \"hi\""), "\"say \"\"hi\"\"\"");
  EXPECT_EQ(CsvQuote("two\nlines"), "\"two\nlines\"");
  EXPECT_EQ(CsvQuote("cr\r"), "\"cr\r\"");
  EXPECT_EQ(CsvRecord({"a", "", "b"}), "a,,b\n");
  EXPECT_EQ(CsvRecord({""}), "\"\"\n");  // not a blank line
}

TEST(Csv, RoundTripsCommasQuotesLineBreaksAndEmptyCells) {
  const std::vector<std::string> header{"name", "note", "empty"};
  const std::vector<std::vector<std::string>> rows{
      {"a, b", "say \"hi\"", ""}, {"", "two\nlines\r\nand crlf", "\"\""}, {"", "", ""}, {",", "\"", "\n"}};
  CsvWriter w(header);
  for (const auto& r : rows) w.Row(r);
  EXPECT_EQ(w.rows(), 4);
  const CsvTable t = ParseCsv(w.text(), "t.csv");
  EXPECT_EQ(t.header, header);
  EXPECT_EQ(t.rows, rows);
  EXPECT_EQ(t.lines, (std::vector<int>{2, 3, 6, 7}));  // the second row spans three lines
  EXPECT_EQ(t.Where(2), "t.csv: line 6");
  EXPECT_EQ(t.Column("empty"), 2u);
  EXPECT_NE(ErrorOf([&] { t.Column("missing"); }).find("t.csv: no column 'missing'"), std::string::npos);

  // a one-column file whose cell is empty reads back as that cell, not as a blank line
  CsvWriter one({"x"});
  one.Row(std::vector<std::string>{""});
  EXPECT_EQ(ParseCsv(one.text(), "one.csv").rows, (std::vector<std::vector<std::string>>{{""}}));
}

TEST(Csv, CellsAreTextWholeNumbersOrNumbersInAStatedFormat) {
  CsvWriter w({"s", "i", "u", "b", "g", "f"});
  w.Row({"x", -3, uint64_t{18446744073709551615ull}, true, CsvCell(0.1, NumberFormat::General()),
         CsvCell(2.0 / 3, NumberFormat::Fixed(2))});
  w.Row(
      {std::string("y"), 0, 1ull, false, CsvCell(1e-5, NumberFormat::General()), CsvCell(NAN, NumberFormat::Fixed(2))});
  EXPECT_EQ(w.text(), "s,i,u,b,g,f\nx,-3,18446744073709551615,1,0.1,0.67\ny,0,1,0,1e-05,nan\n");
  EXPECT_EQ(FormatDouble(123456789.0, NumberFormat::General()), "1.23457e+08");  // as ostream << double
  EXPECT_EQ(FormatDouble(0.5, NumberFormat::General(3)), "0.5");
  EXPECT_NE(ErrorOf([&] { w.Row({"only", 1}); }).find("has 2 cells for 6 columns"), std::string::npos);
  EXPECT_THROW(CsvWriter(std::vector<std::string>{}), UserError);
}

TEST(Csv, WriteIsAtomicAndLeavesNoTemporary) {
  TempDir d;
  CsvWriter w({"a", "b"});
  w.Row({"1", "x, y"});
  w.Write(d / "t.csv");
  w.Row({"2", "z"});
  w.Write(d / "t.csv");  // replaces the file whole
  EXPECT_EQ(ReadFile(d / "t.csv"), "a,b\n1,\"x, y\"\n2,z\n");
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(d.path())) names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"t.csv"});
  EXPECT_EQ(ReadCsv(d / "t.csv").rows.size(), 2u);
}

TEST(Csv, ReadsCrlfBlankLinesAndATornLastRecord) {
  const CsvTable t = ParseCsv("a,b\r\n1,2\r\n\r\n\n3,\"4\"\r\n5,6", "t.csv");
  EXPECT_EQ(t.header, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(t.rows, (std::vector<std::vector<std::string>>{{"1", "2"}, {"3", "4"}, {"5", "6"}}));
  EXPECT_EQ(t.lines, (std::vector<int>{2, 5, 6}));
  // a quote inside an unquoted field is a character; without a header rows may differ in width
  const CsvTable n = ParseCsv("a\"b,c\nd\n", "n.csv", CsvHeader::kNone);
  EXPECT_TRUE(n.header.empty());
  EXPECT_EQ(n.rows, (std::vector<std::vector<std::string>>{{"a\"b", "c"}, {"d"}}));
  EXPECT_EQ(ParseCsv("", "e.csv", CsvHeader::kNone).rows.size(), 0u);
}

TEST(Csv, MalformedInputIsNamedWithFileAndLine) {
  // an unterminated quote: the line where the field opened
  EXPECT_NE(ErrorOf([] {
              ParseCsv("a,b\n1,2\n3,\"four\n5,6\n", "runs.csv");
            }).find("runs.csv: line 3: a quoted field is not closed"),
            std::string::npos);
  // a row of the wrong width: the line it starts on (after a quoted line break)
  EXPECT_NE(
      ErrorOf([] { ParseCsv("a,b\n\"x\ny\",2\n1,2,3\n", "w.csv"); }).find("w.csv: line 4: 3 cells, the header has 2"),
      std::string::npos);
  EXPECT_NE(ErrorOf([] { ParseCsv("a,b\n1\n", "w.csv"); }).find("w.csv: line 2: 1 cells, the header has 2"),
            std::string::npos);
  // text after a closing quote
  EXPECT_NE(ErrorOf([] { ParseCsv("a,b\n\"x\"y,2\n", "q.csv"); }).find("q.csv: line 2: text after the closing quote"),
            std::string::npos);
  // no header at all
  EXPECT_NE(ErrorOf([] { ParseCsv("\n\n", "h.csv"); }).find("h.csv: empty CSV file"), std::string::npos);
  // a file that cannot be read is named too
  TempDir d;
  EXPECT_NE(ErrorOf([&] { ReadCsv(d / "missing.csv"); }).find("missing.csv"), std::string::npos);
}

TEST(Progress, DurationsInUnitsAndAsAClock) {
  EXPECT_EQ(FormatDuration(42.4, DurationStyle::kUnits), "42s");
  EXPECT_EQ(FormatDuration(187.9, DurationStyle::kUnits), "3m07s");
  EXPECT_EQ(FormatDuration(3900, DurationStyle::kUnits), "1h05m");
  EXPECT_EQ(FormatDuration(NAN, DurationStyle::kUnits), "?");
  EXPECT_EQ(FormatDuration(-1, DurationStyle::kUnits), "?");
  EXPECT_EQ(FormatDuration(42.4, DurationStyle::kClock), "0:42");
  EXPECT_EQ(FormatDuration(187.6, DurationStyle::kClock), "3:08");
  EXPECT_EQ(FormatDuration(3900, DurationStyle::kClock), "1:05:00");
  EXPECT_EQ(FormatDuration(INFINITY, DurationStyle::kClock), "--:--");
  EXPECT_EQ(FormatDuration(1e300, DurationStyle::kClock), "--:--");
  EXPECT_EQ(SecondsLeft(100, 4), 25);
  EXPECT_TRUE(std::isnan(SecondsLeft(100, 0)));
}

}  // namespace
}  // namespace plex
