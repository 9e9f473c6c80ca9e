#include "hyservo/io/table_rows.hpp"

#include <charconv>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

#include "hyservo/io/output.hpp"

namespace hyservo {

void CsvRows::columns(const std::vector<std::string>& names) {
  for (const std::string& n : names) {
    separate();
    out_ += n;
  }
  end_row();
}

void CsvRows::separate() {
  if (!first_) out_ += ',';
  first_ = false;
}

void CsvRows::count(std::uint64_t v) {
  separate();
  out_ += std::to_string(v);
}

void CsvRows::number(std::optional<double> v) {
  separate();
  if (v) append_number(out_, *v);
}

void CsvRows::text(std::string_view v, bool quoted) {
  separate();
  if (quoted) out_ += '"';
  out_ += v;
  if (quoted) out_ += '"';
}

void CsvRows::end_row() {
  out_ += '\n';
  first_ = true;
  if (stream_ != nullptr && out_.size() >= (std::size_t{1} << 20)) finish();
}

void CsvRows::finish() {
  if (stream_ == nullptr) return;
  stream_->write(out_.data(), static_cast<std::streamsize>(out_.size()));
  out_.clear();
}

void TableColumns::columns(const std::vector<std::string>& names) {
  columns_.clear();
  for (const std::string& n : names) {
    Column c;
    c.name = n;
    columns_.push_back(std::move(c));
  }
  cell_ = 0;
}

TableColumns::Column& TableColumns::next() {
  if (cell_ >= columns_.size()) throw std::logic_error("TableColumns: more cells than columns");
  return columns_[cell_++];
}

void TableColumns::count(std::uint64_t v) {
  next().numbers.push_back(static_cast<double>(v));
}

void TableColumns::number(std::optional<double> v) {
  next().numbers.push_back(v.value_or(std::numeric_limits<double>::quiet_NaN()));
}

void TableColumns::text(std::string_view v, bool /*quoted*/) {
  Column& c = next();
  c.is_text = true;
  c.texts.emplace_back(v);
}

namespace {
// The cell as a number, if all of it reads as one (empty: NaN).
std::optional<double> as_number(const std::string& cell) {
  if (cell.empty()) return std::numeric_limits<double>::quiet_NaN();
  double v = 0.0;
  const char* begin = cell.data() + (cell.front() == '+' ? 1 : 0);  // TOML's +1.5 reads as 1.5
  const char* end = cell.data() + cell.size();
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (ec != std::errc() || ptr != end) return std::nullopt;
  return v;
}
}  // namespace

std::vector<TableColumns::Column> TableColumns::take() {
  for (Column& c : columns_) {
    if (!c.is_text) continue;
    std::vector<double> numbers;
    numbers.reserve(c.texts.size());
    bool all = true;
    for (const std::string& t : c.texts) {
      const std::optional<double> v = as_number(t);
      if (!v) {
        all = false;
        break;
      }
      numbers.push_back(*v);
    }
    if (all) {
      c.is_text = false;
      c.numbers = std::move(numbers);
      c.texts.clear();
    }
  }
  return std::move(columns_);
}

}  // namespace hyservo
