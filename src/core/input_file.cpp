#include "input_file.hpp"

#include <algorithm>
#include <system_error>

namespace hyservo::detail {

std::string larger_than(std::uintmax_t limit) {
  const std::string size = limit >= (std::uintmax_t{1} << 20) ? std::to_string(limit >> 20) + " MiB"
                                                              : std::to_string(limit) + " bytes";
  return "larger than " + size + "; not a file hyservo reads";
}

std::unique_ptr<CappedFileBuffer> CappedFileBuffer::open(const std::filesystem::path& path,
                                                         std::uintmax_t limit,
                                                         const std::string& noun,
                                                         const std::string& cannot_open,
                                                         std::string& why) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    why = "is a folder, not a " + noun;
    return nullptr;
  }
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) {
    why = cannot_open;
    return nullptr;
  }
  return std::unique_ptr<CappedFileBuffer>(new CappedFileBuffer(f, limit));
}

CappedFileBuffer::int_type CappedFileBuffer::underflow() {
  if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
  if (left_ == 0) {
    // The limit reached with more to come? (Asked once: a second look would read past that byte.)
    if (!capped_) capped_ = std::fgetc(file_.get()) != EOF;
    return traits_type::eof();
  }
  const std::size_t want = static_cast<std::size_t>(std::min<std::uintmax_t>(left_, kChunk));
  const std::size_t got = std::fread(chunk_.data(), 1, want, file_.get());
  if (got == 0) return traits_type::eof();
  left_ -= got;
  setg(chunk_.data(), chunk_.data(), chunk_.data() + got);
  return traits_type::to_int_type(*gptr());
}

}  // namespace hyservo::detail
