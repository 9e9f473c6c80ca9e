#include "hyservo/io/results_folder.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>
#include <system_error>

#include "hyservo/core/version.hpp"
#include "hyservo/io/json_input.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/scenario/scenario.hpp"

namespace hyservo {
namespace {

namespace fs = std::filesystem;
using Kind = ResultsFolderError::Kind;

bool process_alive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

// The PID at the end of a leftover's name (".x.csv.tmp123", ".hyservo.staging-123"), or -1.
long trailing_pid(const std::string& name, const std::string& marker) {
  const std::size_t at = name.rfind(marker);
  if (at == std::string::npos || at + marker.size() == name.size()) return -1;
  const std::string digits = name.substr(at + marker.size());
  if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
    return -1;
  }
  return digits.size() > 9 ? -1 : std::stol(digits);
}

// A manifest entry is a relative path that stays inside the folder (a manifest is a file
// anyone can edit: nothing in it may make hyservo remove a file elsewhere).
bool safe_relative(const std::string& name) {
  const fs::path p(name);
  if (name.empty() || p.is_absolute()) return false;
  for (const auto& part : p) {
    if (part == ".." || part == ".") return false;
  }
  return true;
}

// Whether dir / name reaches a regular file without passing a symbolic link (a manifest entry
// through a linked subfolder would otherwise name a file outside the folder).
bool regular_file_inside(const fs::path& dir, const std::string& name) {
  std::error_code ec;
  fs::path at = dir;
  for (const auto& part : fs::path(name)) {
    at /= part;
    const fs::file_status st = fs::symlink_status(at, ec);
    if (ec || fs::is_symlink(st)) return false;
  }
  return fs::is_regular_file(fs::symlink_status(at, ec)) && !ec;
}

bool matches_legacy(const std::string& name, const std::vector<std::string>& patterns) {
  for (const std::string& p : patterns) {
    if (p.size() > 1 && p[0] == '*') {
      const std::string ext = p.substr(1);
      if (name.size() > ext.size() &&
          name.compare(name.size() - ext.size(), ext.size(), ext) == 0) {
        return true;
      }
    } else if (name == p) {
      return true;
    }
  }
  return false;
}

std::string os_error(const std::string& what) {
  return what + ": " + std::strerror(errno);
}

}  // namespace

ResultsFolder::ResultsFolder(fs::path dir, ResultsFolderOptions options)
    : dir_(std::move(dir)), options_(std::move(options)) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) {
    throw ResultsFolderError(Kind::cannot_write, dir_.string() + ": cannot create the folder" +
                                                     (ec ? ": " + ec.message() : std::string()));
  }
  const fs::path lock = file(".lock");
  // Never through a link or into anything but a plain file of its own: a lock that is a
  // symbolic link would have the file it names truncated (O_NOFOLLOW refuses it with ELOOP),
  // and a FIFO would block the open (O_NONBLOCK, then refused as not a regular file).
  lock_fd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW | O_NONBLOCK, 0644);
  if (lock_fd_ < 0 && errno == ELOOP) {
    throw ResultsFolderError(Kind::cannot_write,
                             lock.string() +
                                 " is a symbolic link; hyservo does not follow it (nothing was "
                                 "written). Remove it, or give another --out");
  }
  if (lock_fd_ < 0) throw ResultsFolderError(Kind::cannot_write, os_error(lock.string()));
  struct stat st {};
  if (::fstat(lock_fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw ResultsFolderError(Kind::cannot_write, lock.string() +
                                                     " is not a regular file (nothing was "
                                                     "written). Remove it, or give another --out");
  }
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    char holder[128] = {};
    const ssize_t n = ::pread(lock_fd_, holder, sizeof holder - 1, 0);
    std::string who = n > 0 ? std::string(holder, static_cast<std::size_t>(n)) : "";
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw ResultsFolderError(Kind::busy,
                             dir_.string() + " is being written by another hyservo (" +
                                 (who.empty() ? std::string("PID unknown") : "PID " + who) +
                                 "); nothing was written. Wait for it, or give another --out");
  }
  const std::string me = std::to_string(::getpid()) +
                         (options_.command.empty() ? "" : ", hyservo " + options_.command) + "\n";
  if (::ftruncate(lock_fd_, 0) != 0 ||
      ::pwrite(lock_fd_, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
    // The lock holds without the PID in it; only the second writer's message is poorer.
  }
  try {
    remove_leftovers();
    find_earlier_run();
    if ((!earlier_.empty() || manifest_unreadable_) && !options_.replace) {
      const std::string what =
          earlier_.empty()
              ? file(".manifest.json").filename().string() +
                    ", an earlier run's list of files that cannot be read"
              : earlier_.front() + (earlier_.size() > 1
                                        ? " and " + std::to_string(earlier_.size() - 1) + " more"
                                        : "");
      throw ResultsFolderError(Kind::earlier_run,
                               dir_.string() + " holds an earlier run (" + what +
                                   "); nothing was written. Use --force to replace it, or "
                                   "another --out");
    }
    staging_ = file((".staging-" + std::to_string(::getpid())).c_str());
    fs::remove_all(staging_, ec);
    fs::create_directory(staging_, ec);
    if (ec) {
      throw ResultsFolderError(Kind::cannot_write,
                               staging_.string() + ": cannot create: " + ec.message());
    }
  } catch (...) {
    ::close(lock_fd_);
    lock_fd_ = -1;
    throw;
  }
}

ResultsFolder::~ResultsFolder() {
  std::error_code ec;
  if (!staging_.empty()) fs::remove_all(staging_, ec);
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the flock
}

fs::path ResultsFolder::file(const char* suffix) const {
  return dir_ / (".hyservo" + options_.set + suffix);
}

// The PID of a leftover hyservo can prove is its own by name and kind, or -1: a staging folder
// ".hyservo<set>.staging-<pid>" (a folder, not a link), or a temporary_beside() file
// ".<name>.<counter>.tmp<pid>" (a regular file). A user's ".notes.tmp123" is neither.
long own_leftover_pid(const fs::directory_entry& e) {
  std::error_code ec;
  const std::string name = e.path().filename().string();
  const fs::file_status st = e.symlink_status(ec);
  if (ec || name.empty() || name[0] != '.') return -1;
  if (name.rfind(".hyservo", 0) == 0 && fs::is_directory(st)) {
    return trailing_pid(name, ".staging-");
  }
  if (!fs::is_regular_file(st)) return -1;
  const long pid = trailing_pid(name, ".tmp");
  const std::size_t tmp = name.rfind(".tmp");
  const std::size_t dot =
      tmp == std::string::npos || tmp == 0 ? std::string::npos : name.rfind('.', tmp - 1);
  if (pid < 0 || dot == std::string::npos || dot == 0 || dot + 1 == tmp) return -1;
  const bool counter =
      std::all_of(name.begin() + static_cast<long>(dot) + 1, name.begin() + static_cast<long>(tmp),
                  [](char c) { return c >= '0' && c <= '9'; });
  return counter ? pid : -1;
}

void ResultsFolder::remove_leftovers() {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir_, ec)) {
    const std::string name = e.path().filename().string();
    const long pid = own_leftover_pid(e);
    if (pid < 0 || pid == ::getpid() || process_alive(pid)) continue;
    std::error_code rm;
    fs::remove_all(e.path(), rm);
    if (!rm) leftovers_.push_back(name);
  }
  std::sort(leftovers_.begin(), leftovers_.end());
}

void ResultsFolder::find_earlier_run() {
  std::error_code ec;
  const fs::path manifest = file(".manifest.json");
  if (fs::exists(manifest, ec)) {
    has_manifest_ = true;
    std::string text, why;
    nlohmann::json j;
    if (read_input_file(manifest.string(), text, why)) {
      j = parse_json_input_or_discarded(text);
    }
    if (j.is_object() && j.contains("files") && j["files"].is_array()) {
      for (const auto& f : j["files"]) {
        if (!f.is_string() || !safe_relative(f.get<std::string>())) continue;
        if (regular_file_inside(dir_, f.get<std::string>()))
          earlier_.push_back(f.get<std::string>());
      }
    }
    // A manifest that cannot be read (empty, not JSON, no list of files) still says a run was
    // here: refused without --force; with it, it names nothing to remove and the run's files
    // are replaced by name.
    manifest_unreadable_ = !(j.is_object() && j.contains("files") && j["files"].is_array());
  } else if (!options_.legacy_names.empty()) {
    for (const auto& e : fs::directory_iterator(dir_, ec)) {
      const std::string name = e.path().filename().string();
      if (matches_legacy(name, options_.legacy_names)) earlier_.push_back(name);
    }
  }
  std::sort(earlier_.begin(), earlier_.end());
}

std::vector<std::string> ResultsFolder::commit() {
  std::error_code ec;
  std::vector<std::string> written;
  for (auto it = fs::recursive_directory_iterator(staging_, ec);
       it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (ec) break;
    if (it->is_regular_file(ec)) {
      written.push_back(fs::relative(it->path(), staging_, ec).generic_string());
    }
  }
  if (ec) {
    throw ResultsFolderError(Kind::cannot_write,
                             staging_.string() + ": cannot list: " + ec.message());
  }
  std::sort(written.begin(), written.end());
  const std::set<std::string> now(written.begin(), written.end());
  auto write_manifest = [&](const std::set<std::string>& files) {
    nlohmann::json j = {{"hyservo_version", kVersion},
                        {"command", options_.command},
                        {"files", nlohmann::json::array()}};
    for (const auto& f : files) j["files"].push_back(f);
    try {
      write_file_atomically(file(".manifest.json"), j.dump(2) + "\n");
    } catch (const std::exception& e) {
      throw ResultsFolderError(Kind::cannot_write, e.what());
    }
  };
  // First the union, so that a crash part-way leaves every file of either run accounted for.
  std::set<std::string> both(now);
  if (has_manifest_) both.insert(earlier_.begin(), earlier_.end());
  write_manifest(both);
  for (const std::string& f : written) {
    const fs::path to = dir_ / f;
    fs::create_directories(to.parent_path(), ec);
    fs::rename(staging_ / f, to, ec);
    if (ec) {
      throw ResultsFolderError(Kind::cannot_write, to.string() +
                                                       ": cannot move the new file "
                                                       "into place: " +
                                                       ec.message());
    }
  }
  if (has_manifest_) {
    for (const std::string& f : earlier_) {
      if (!now.count(f)) fs::remove(dir_ / f, ec);
    }
  }
  write_manifest(now);
  fs::remove_all(staging_, ec);
  staging_.clear();
  return written;
}

}  // namespace hyservo
