// Writing files so that a reader never sees half of one: a temporary beside the file, renamed
// into place when whole (the CSV of a run streamed, summaries and samples.csv in one piece or
// streamed); the numbers in their shortest round-trip form.
#include <fcntl.h>
#include <stdio.h>  // renameat2
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

#include "hyservo/io/output.hpp"

namespace hyservo {

namespace {
// A failed write, with the system's reason when it gave one: "No space left on device", or
// "File too large" past a file-size limit (ulimit -f; the CLI ignores SIGXFSZ so that it gets
// here).
std::runtime_error write_failed(const std::filesystem::path& path) {
  const int error = errno;
  return std::runtime_error(
      path.string() + ": write failed: " + (error != 0 ? std::strerror(error) : "disk full?"));
}
}  // namespace

std::filesystem::path temporary_beside(const std::filesystem::path& path) {
  static std::atomic<unsigned long> written{0};
  std::string name(1, '.');  // built by appending: GCC 12 warns falsely on "." + string
  name.append(path.filename().string())
      .append(".")
      .append(std::to_string(written.fetch_add(1, std::memory_order_relaxed)))
      .append(".tmp")
      .append(std::to_string(::getpid()));
  return path.parent_path() / name;
}

namespace {

// The finished temporary renamed to its final name; when that fails it is removed and the
// error says so (a reader never sees a half-written file under the final name).
void move_into_place(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(path.string() + ": cannot rename into place: " + ec.message());
  }
}

// The same where nothing may be at `path`: one step that fails if something is (renameat2's
// RENAME_NOREPLACE; a hard link then the temporary's removal where the file system lacks it).
void move_into_new_place(const std::filesystem::path& tmp, const std::filesystem::path& path) {
  int rc = ::renameat2(AT_FDCWD, tmp.c_str(), AT_FDCWD, path.c_str(), RENAME_NOREPLACE);
  if (rc != 0 && (errno == EINVAL || errno == ENOSYS)) {
    rc = ::link(tmp.c_str(), path.c_str());
    if (rc == 0) ::unlink(tmp.c_str());
  }
  if (rc != 0) {
    const int error = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(
        path.string() + (error == EEXIST
                             ? std::string(": exists (made while this wrote)")
                             : ": cannot move into place: " + std::string(std::strerror(error))));
  }
}

}  // namespace

void append_number(std::string& out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

std::string to_csv(const TimeSeries& series) {
  std::string out;
  for (std::size_t i = 0; i < series.names.size(); ++i) {
    if (i) out += ',';
    out += series.names[i];
  }
  out += '\n';
  const std::size_t rows = series.rows();
  out.reserve(out.size() + rows * series.names.size() * 14);
  for (std::size_t r = 0; r < rows; ++r) {
    for (std::size_t c = 0; c < series.columns.size(); ++c) {
      if (c) out += ',';
      append_number(out, series.columns[c][r]);
    }
    out += '\n';
  }
  return out;
}

CsvFileSink::CsvFileSink(std::filesystem::path path)
    : path_(std::move(path)), tmp_(temporary_beside(path_)) {
  file_ = std::fopen(tmp_.c_str(), "wb");
  if (!file_) throw std::runtime_error(tmp_.string() + ": cannot open for writing");
  buffer_.reserve(1 << 20);
}

CsvFileSink::~CsvFileSink() {
  if (file_) {
    std::fclose(file_);
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void CsvFileSink::flush() {
  if (!buffer_.empty() && std::fwrite(buffer_.data(), 1, buffer_.size(), file_) != buffer_.size()) {
    throw write_failed(path_);
  }
  buffer_.clear();
}

void CsvFileSink::begin(const std::vector<std::string>& names) {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) buffer_ += ',';
    buffer_ += names[i];
  }
  buffer_ += '\n';
}

void CsvFileSink::row(std::span<const double> values) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) buffer_ += ',';
    append_number(buffer_, values[i]);
  }
  buffer_ += '\n';
  ++rows_;
  if (buffer_.size() > (1u << 20) - 512) flush();
}

void CsvFileSink::end(bool /*completed*/) {
  flush();
  const bool ok = std::fflush(file_) == 0;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok) {
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
    throw write_failed(path_);
  }
  move_into_place(tmp_, path_);
}

namespace {

// Writes the temporary beside `path` whole: its path, or throws (the temporary removed).
std::filesystem::path write_temporary(const std::filesystem::path& path,
                                      const std::function<void(std::ostream&)>& write) {
  std::filesystem::path tmp = temporary_beside(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp.string() + ": cannot open for writing");
    try {
      write(out);
    } catch (...) {
      out.close();
      std::filesystem::remove(tmp);
      throw;
    }
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(tmp);
      throw write_failed(path);
    }
  }
  return tmp;
}

}  // namespace

void write_stream_atomically(const std::filesystem::path& path,
                             const std::function<void(std::ostream&)>& write) {
  move_into_place(write_temporary(path, write), path);
}

void write_new_file(const std::filesystem::path& path,
                    const std::function<void(std::ostream&)>& write) {
  move_into_new_place(write_temporary(path, write), path);
}

void write_file_atomically(const std::filesystem::path& path, const std::string& contents) {
  write_stream_atomically(path, [&contents](std::ostream& out) {
    out.write(contents.data(), static_cast<std::streamsize>(contents.size()));
  });
}

void write_csv(const std::filesystem::path& path, const TimeSeries& series) {
  write_file_atomically(path, to_csv(series));
}

}  // namespace hyservo
