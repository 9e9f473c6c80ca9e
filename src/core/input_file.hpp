// Reading an input file with a cap on its size: what the scenario reader (read_input_file) and
// the merge's partial reader (read_partial_file) share, so that a folder, an unopenable file and
// an endless or huge one (/dev/zero, a pipe, a device) are refused the same way, by name, before
// or while reading, never after reading to the end.
#pragma once

#include <array>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <streambuf>
#include <string>

namespace hyservo::detail {

/// The refusal of an input past `limit` bytes: "larger than 16 MiB; not a file hyservo reads"
/// (in bytes below 1 MiB).
std::string larger_than(std::uintmax_t limit);

/// A file's bytes as a stream buffer, 64 kB at a time and at most `limit` bytes in all, then the
/// end; capped() says whether the file went on past the limit.
class CappedFileBuffer : public std::streambuf {
 public:
  /// Opens `path`; null with `why` set when it is a folder ("is a folder, not a " + `noun`) or
  /// cannot be opened (`cannot_open`).
  static std::unique_ptr<CappedFileBuffer> open(const std::filesystem::path& path,
                                                std::uintmax_t limit, const std::string& noun,
                                                const std::string& cannot_open, std::string& why);
  bool capped() const noexcept { return capped_; }
  /// Whether reading ended because a stop was requested (stop_requested()) while a pipe, FIFO or
  /// device had nothing to read: such an input is waited on in steps, never in one blocking call.
  bool interrupted() const noexcept { return interrupted_; }

 protected:
  int_type underflow() override;

 private:
  CappedFileBuffer(std::FILE* f, std::uintmax_t limit, bool waits) noexcept
      : file_(f, &std::fclose), left_(limit), waits_(waits) {}
  bool wait_for_input();
  static constexpr std::size_t kChunk = std::size_t{1} << 16;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::uintmax_t left_;
  bool capped_ = false;
  bool waits_;  // not a regular file: may have nothing to read yet
  bool interrupted_ = false;
  std::array<char, kChunk> chunk_{};
};

}  // namespace hyservo::detail
