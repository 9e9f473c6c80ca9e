// A study's table (samples.csv, the batch CSV) cell by cell, so that one function lists a table's
// rows and each reader takes them as it needs: CsvRows writes the CSV text the tool writes,
// TableColumns collects the columns (numbers as doubles, text as strings) for the Python module.
#pragma once

#include <cstdint>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace hyservo {

/// What a table's rows are told, in order: the column names once, then each row's cells, one call
/// per column, and end_row().
class RowSink {
 public:
  virtual ~RowSink() = default;
  virtual void columns(const std::vector<std::string>& names) = 0;
  /// A whole number (a sample index, a seed, a 0/1 flag).
  virtual void count(std::uint64_t v) = 0;
  /// A number, or an empty cell when there is none.
  virtual void number(std::optional<double> v) = 0;
  /// Text (the caller removes what the format cannot hold); `quoted`: between double quotes.
  virtual void text(std::string_view v, bool quoted = false) = 0;
  virtual void end_row() = 0;
};

/// The CSV the tool writes: a header row, cells separated by commas, numbers in shortest
/// round-trip form (append_number), into a string; with an ostream, written there whenever about
/// 1 MB is held (the table is never held whole) and at the end (finish()).
class CsvRows final : public RowSink {
 public:
  explicit CsvRows(std::ostream* stream = nullptr) : stream_(stream) {}
  void columns(const std::vector<std::string>& names) override;
  void count(std::uint64_t v) override;
  void number(std::optional<double> v) override;
  void text(std::string_view v, bool quoted) override;
  void end_row() override;
  /// Writes what is held to the stream (no-op without one).
  void finish();
  /// The text (without a stream: all of it).
  const std::string& text() const noexcept { return out_; }

 private:
  void separate();
  std::ostream* stream_;
  std::string out_;
  bool first_ = true;
};

/// The columns of a table. A column of text cells whose every non-empty cell reads as a number
/// (strtod's syntax, the whole cell) is made numbers, empty cells NaN: as reading the CSV back
/// gives them (a grid key's values, a failure column with no failure).
class TableColumns final : public RowSink {
 public:
  struct Column {
    std::string name;
    bool is_text = false;
    std::vector<double> numbers;
    std::vector<std::string> texts;
  };
  void columns(const std::vector<std::string>& names) override;
  void count(std::uint64_t v) override;
  void number(std::optional<double> v) override;
  void text(std::string_view v, bool quoted) override;
  void end_row() override { cell_ = 0; }
  /// The columns, text ones made numbers where they all read as numbers.
  std::vector<Column> take();

 private:
  Column& next();
  std::vector<Column> columns_;
  std::size_t cell_ = 0;
};

}  // namespace hyservo
