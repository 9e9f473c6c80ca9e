// A study's table cell by cell: the CSV text and the columns for Python from the same rows.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <string>

#include "hyservo/io/table_rows.hpp"

namespace hyservo {
namespace {

void rows(RowSink& sink) {
  sink.columns({"sample", "value", "key", "failure"});
  sink.count(7);
  sink.number(0.1);
  sink.text("+1.5");
  sink.text("", true);
  sink.end_row();
  sink.count(8);
  sink.number(std::nullopt);
  sink.text("24");
  sink.text("bad, really", true);
  sink.end_row();
}

TEST(TableRows, CsvIsTheToolsFormat) {
  CsvRows csv;
  rows(csv);
  EXPECT_EQ(csv.text(), "sample,value,key,failure\n7,0.1,+1.5,\"\"\n8,,24,\"bad, really\"\n");
  std::ostringstream stream;
  CsvRows streamed(&stream);
  rows(streamed);
  streamed.finish();
  EXPECT_EQ(stream.str(), csv.text());
  EXPECT_TRUE(streamed.text().empty());  // handed over to the stream
}

TEST(TableRows, ColumnsAreNumbersWhereEveryCellReadsAsOne) {
  TableColumns table;
  rows(table);
  const std::vector<TableColumns::Column> c = table.take();
  ASSERT_EQ(c.size(), 4u);
  EXPECT_EQ(c[0].name, "sample");
  EXPECT_EQ(c[0].numbers, (std::vector<double>{7.0, 8.0}));
  EXPECT_EQ(c[1].numbers[0], 0.1);
  EXPECT_TRUE(std::isnan(c[1].numbers[1]));  // an empty cell
  EXPECT_FALSE(c[2].is_text);                // "+1.5" and "24" read as numbers
  EXPECT_EQ(c[2].numbers, (std::vector<double>{1.5, 24.0}));
  EXPECT_TRUE(c[3].is_text);  // "bad, really" does not
  EXPECT_EQ(c[3].texts, (std::vector<std::string>{"", "bad, really"}));
  TableColumns special;  // TOML's signed inf and nan, and a negative number
  special.columns({"v"});
  for (const char* cell : {"-inf", "nan", "-3", "+inf"}) {
    special.text(cell, false);
    special.end_row();
  }
  const auto v = special.take().front();
  ASSERT_FALSE(v.is_text);
  EXPECT_EQ(v.numbers[0], -INFINITY);
  EXPECT_TRUE(std::isnan(v.numbers[1]));
  EXPECT_EQ(v.numbers[2], -3.0);
  EXPECT_EQ(v.numbers[3], INFINITY);
  TableColumns wide;
  wide.columns({"one"});
  wide.count(1);
  EXPECT_THROW(wide.count(2), std::logic_error);
}

}  // namespace
}  // namespace hyservo
