#include "input_file.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <system_error>

#include "hyservo/core/interrupt.hpp"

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
  // A FIFO opened for reading blocks until a writer comes, and a pipe's read until it writes,
  // and the CLI's stop handler does not interrupt a system call: such inputs are opened without
  // blocking and waited on in steps that look at stop_requested() (wait_for_input()).
  struct stat st {};
  const bool waits = ::stat(path.c_str(), &st) == 0 && !S_ISREG(st.st_mode);
  std::FILE* f = nullptr;
  if (waits) {
    const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    f = fd >= 0 ? ::fdopen(fd, "rb") : nullptr;
    if (fd >= 0 && f == nullptr) ::close(fd);
  } else {
    f = std::fopen(path.c_str(), "rb");
  }
  if (f == nullptr) {
    why = cannot_open;
    return nullptr;
  }
  return std::unique_ptr<CappedFileBuffer>(new CappedFileBuffer(f, limit, waits));
}

// Until the input has bytes or its end (a writer came and went): false when a stop was requested
// first. A FIFO that never had a writer reports neither, so the wait goes on until one comes.
bool CappedFileBuffer::wait_for_input() {
  pollfd p{::fileno(file_.get()), POLLIN, 0};
  for (;;) {
    if (stop_requested()) {
      interrupted_ = true;
      return false;
    }
    const int ready = ::poll(&p, 1, 100);
    if (ready > 0) return true;
    if (ready < 0 && errno != EINTR) return true;  // let the read report it
  }
}

CappedFileBuffer::int_type CappedFileBuffer::underflow() {
  if (gptr() < egptr()) return traits_type::to_int_type(*gptr());
  if (left_ == 0) {
    // The limit reached with more to come? (Asked once: a second look would read past that byte.)
    if (!capped_) capped_ = (!waits_ || wait_for_input()) && std::fgetc(file_.get()) != EOF;
    return traits_type::eof();
  }
  const std::size_t want = static_cast<std::size_t>(std::min<std::uintmax_t>(left_, kChunk));
  std::size_t got = 0;
  if (waits_) {  // one read of what is there (the descriptor does not block)
    for (;;) {
      if (!wait_for_input()) return traits_type::eof();
      const ssize_t n = ::read(::fileno(file_.get()), chunk_.data(), want);
      if (n >= 0) {
        got = static_cast<std::size_t>(n);
        break;
      }
      if (errno != EAGAIN && errno != EINTR) return traits_type::eof();
    }
  } else {
    got = std::fread(chunk_.data(), 1, want, file_.get());
  }
  if (got == 0) return traits_type::eof();
  left_ -= got;
  setg(chunk_.data(), chunk_.data(), chunk_.data() + got);
  return traits_type::to_int_type(*gptr());
}

}  // namespace hyservo::detail
