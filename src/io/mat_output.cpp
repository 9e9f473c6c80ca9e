#include "hyservo/io/mat_output.hpp"

#include <matio.h>

#include <cctype>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <system_error>

#include "hyservo/io/output.hpp"

namespace hyservo {
namespace {

struct VarDeleter {
  void operator()(matvar_t* v) const noexcept { Mat_VarFree(v); }
};
using Var = std::unique_ptr<matvar_t, VarDeleter>;

Var doubles(const char* name, const std::vector<double>& values) {
  size_t dims[2] = {values.size(), 1};
  // matio copies the data (opt 0): the variable owns what it writes.
  return Var(Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                           const_cast<double*>(values.data()), 0));
}

// UTF-8 to the UTF-16 code units MATLAB's char holds (outside the BMP: '?').
std::vector<mat_uint16_t> utf16(const std::string& s) {
  std::vector<mat_uint16_t> out;
  for (std::size_t i = 0; i < s.size();) {
    const auto c = static_cast<unsigned char>(s[i]);
    unsigned code = '?';
    std::size_t n = 1;
    if (c < 0x80) {
      code = c;
    } else if ((c & 0xE0) == 0xC0 && i + 1 < s.size()) {
      code = ((c & 0x1FU) << 6) | (static_cast<unsigned char>(s[i + 1]) & 0x3FU);
      n = 2;
    } else if ((c & 0xF0) == 0xE0 && i + 2 < s.size()) {
      code = ((c & 0x0FU) << 12) | ((static_cast<unsigned char>(s[i + 1]) & 0x3FU) << 6) |
             (static_cast<unsigned char>(s[i + 2]) & 0x3FU);
      n = 3;
    } else if ((c & 0xF8) == 0xF0) {
      n = 4;
    }
    out.push_back(static_cast<mat_uint16_t>(code));
    i += n;
  }
  return out;
}

Var from_json(const char* name, const nlohmann::json& j);

Var struct_from_json(const char* name, const nlohmann::json& j) {
  std::vector<std::string> keys;
  for (const auto& [k, v] : j.items()) {
    if (!valid_matlab_name(k)) {
      throw std::invalid_argument("summary key '" + k + "' is not a MATLAB field name");
    }
    keys.push_back(k);
  }
  std::vector<const char*> fields;
  fields.reserve(keys.size() + 1);
  for (const std::string& k : keys) fields.push_back(k.c_str());
  fields.push_back(nullptr);
  const size_t dims[2] = {1, 1};
  Var s(Mat_VarCreateStruct2(name, 2, dims, fields.data()));
  if (!s)
    throw std::runtime_error("libmatio could not create the struct '" + std::string(name) + "'");
  for (const std::string& k : keys) {
    Var field = from_json(k.c_str(), j.at(k));
    if (!field) throw std::runtime_error("libmatio could not create the field '" + k + "'");
    // The struct owns the field from here; what it returns is the field's previous value.
    Var previous(Mat_VarSetStructFieldByName(s.get(), k.c_str(), 0, field.release()));
  }
  return s;
}

Var from_json(const char* name, const nlohmann::json& j) {
  if (j.is_object()) return struct_from_json(name, j);
  if (j.is_boolean()) {
    mat_uint8_t b = j.get<bool>() ? 1 : 0;
    size_t dims[2] = {1, 1};
    return Var(Mat_VarCreate(name, MAT_C_UINT8, MAT_T_UINT8, 2, dims, &b, MAT_F_LOGICAL));
  }
  if (j.is_number()) return doubles(name, {j.get<double>()});
  if (j.is_string()) {
    std::vector<mat_uint16_t> text = utf16(j.get<std::string>());
    size_t dims[2] = {1, text.size()};
    return Var(Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT16, 2, dims, text.data(), 0));
  }
  if (j.is_array()) {
    std::vector<double> v;
    bool numbers = true;
    for (const auto& e : j) {
      if (!e.is_number()) {
        numbers = false;
        break;
      }
      v.push_back(e.get<double>());
    }
    if (numbers) return doubles(name, v);
    // Anything else (a list of names, of objects): its JSON text, which MATLAB's jsondecode reads.
    return from_json(name, nlohmann::json(j.dump()));
  }
  return doubles(name, {});  // null: []
}

}  // namespace

bool valid_matlab_name(const std::string& name) noexcept {
  if (name.empty() || name.size() > 63 || !std::isalpha(static_cast<unsigned char>(name[0]))) {
    return false;
  }
  for (const char c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

void MatSeriesBuffer::begin(const std::vector<std::string>& names) {
  names_ = names;
  columns_.assign(names.size(), {});
  values_ = 0;
}

void MatSeriesBuffer::row(std::span<const double> values) {
  values_ += values.size();
  if (values_ > kMatMaxValues) {
    throw std::runtime_error(
        "the .mat output would hold more than 2^27 values (1 GiB) in memory; record fewer "
        "samples (--every N) or use --format csv, which streams");
  }
  for (std::size_t i = 0; i < values.size() && i < columns_.size(); ++i) {
    columns_[i].push_back(values[i]);
  }
}

void MatSeriesBuffer::end(bool /*completed*/) {}

void TeeSink::begin(const std::vector<std::string>& names) {
  a_.begin(names);
  b_.begin(names);
}
void TeeSink::row(std::span<const double> values) {
  a_.row(values);
  b_.row(values);
}
void TeeSink::end(bool completed) {
  a_.end(completed);
  b_.end(completed);
}

void write_mat_file(const std::filesystem::path& path, const MatSeriesBuffer& series,
                    const nlohmann::json& summary) {
  for (const std::string& n : series.names()) {
    if (!valid_matlab_name(n) || n == "summary") {
      throw std::invalid_argument(path.string() + ": column '" + n +
                                  "' is not a MATLAB variable name");
    }
  }
  const std::filesystem::path tmp = temporary_beside(path);
  auto fail = [&](const std::string& what) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(path.string() + ": " + what);
  };
  mat_t* mat = Mat_CreateVer(tmp.c_str(), "hyservo run, MATLAB 5.0 MAT-file", MAT_FT_MAT5);
  if (mat == nullptr) fail("cannot create the file");
  bool ok = true;
  for (std::size_t i = 0; i < series.names().size() && ok; ++i) {
    Var v = doubles(series.names()[i].c_str(), series.columns()[i]);
    ok = v && Mat_VarWrite(mat, v.get(), MAT_COMPRESSION_ZLIB) == 0;
  }
  try {
    Var s = from_json("summary", summary);
    ok = ok && s && Mat_VarWrite(mat, s.get(), MAT_COMPRESSION_ZLIB) == 0;
  } catch (...) {
    Mat_Close(mat);
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw;
  }
  if (Mat_Close(mat) != 0) ok = false;
  if (!ok) fail("write error (disk full?)");
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) fail("cannot rename the temporary file into place: " + ec.message());
}

}  // namespace hyservo
