#include "hyservo/io/table_rows.hpp"

#include <cctype>
#include <cmath>
#include <limits>
#include <locale>
#include <sstream>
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
// The cell as a number, if all of it reads as one (empty: NaN), in the C locale whatever the
// process's: TOML's inf and nan (signed or not) by name, the rest as istream reads a double
// (std::from_chars has no floating-point overloads in libc++ 14).
std::optional<double> as_number(const std::string& cell) {
  if (cell.empty()) return std::numeric_limits<double>::quiet_NaN();
  const bool negative = cell.front() == '-';
  const std::string_view bare =
      std::string_view(cell).substr(cell.front() == '+' || negative ? 1 : 0);
  if (bare == "inf") {
    return negative ? -std::numeric_limits<double>::infinity()
                    : std::numeric_limits<double>::infinity();
  }
  if (bare == "nan") return std::numeric_limits<double>::quiet_NaN();
  if (bare.empty() ||
      !(std::isdigit(static_cast<unsigned char>(bare.front())) || bare.front() == '.')) {
    return std::nullopt;  // no sign twice, no leading space
  }
  std::istringstream in{std::string(cell.front() == '+' ? cell.substr(1) : cell)};
  in.imbue(std::locale::classic());
  double v = 0.0;
  in >> v;
  if (in.fail() || in.peek() != std::char_traits<char>::eof()) return std::nullopt;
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
