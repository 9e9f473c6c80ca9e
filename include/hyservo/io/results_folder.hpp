// A folder of results that one hyservo command writes: it owns the layout, so that nothing
// already written is lost — not by --force, not by a failed or interrupted run, not by a second
// process writing to the same folder.
//
//   DIR/.hyservo<set>.lock            flock'ed for as long as the writer runs; holds its PID
//   DIR/.hyservo<set>.staging-PID/    the new run's files while it runs
//   DIR/.hyservo<set>.manifest.json   the files the last committed run wrote (and only those)
//
// `set` is "" for a whole folder (run, montecarlo, merge, tune) and "-partial-I-of-N" for a
// Monte Carlo shard, so that the shards of one study write to one folder side by side while
// two writers of the same output are refused. A new run is written into the staging folder;
// commit() moves its files into DIR (each by one rename, so a reader never sees half a file),
// then removes the files of the earlier run's manifest that the new run did not write again,
// and writes the new manifest. Files hyservo did not write (a user's own CSV, figures drawn
// by a script) are never removed. Destroyed without commit() — a refused or failed run, an
// exception, a signal — the staging folder is removed and DIR is as it was.
//
// Opening also removes what a killed writer left behind, and only that: staging folders and
// regular temporary files (".NAME.N.tmpPID") whose PID is no longer running.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace hyservo {

/// Why a results folder cannot be written; what() says what and where.
class ResultsFolderError : public std::runtime_error {
 public:
  enum class Kind { busy, earlier_run, cannot_write };
  ResultsFolderError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const noexcept { return kind_; }

 private:
  Kind kind_;
};

struct ResultsFolderOptions {
  bool replace = false;   ///< --force: an earlier run is replaced (on commit) instead of refused
  std::string command{};  ///< for the lock holder's message ("run", "montecarlo", ...)
  std::string set{};      ///< "" the whole folder; a shard's own output otherwise
  /// Without a manifest (a folder of hyservo ≤ 0.4, or a user's), files that count as an earlier
  /// run: exact names, or "*.ext". They are refused without `replace`, and only overwritten by
  /// name with it (never removed: nothing says hyservo wrote them).
  std::vector<std::string> legacy_names = {};
};

class ResultsFolder {
 public:
  /// Creates `dir` if needed, takes its lock, removes stale leftovers and looks for an earlier
  /// run. Throws ResultsFolderError: busy (another live process holds the lock; the message
  /// names its PID), earlier_run (without `replace`; nothing was changed), cannot_write.
  ResultsFolder(std::filesystem::path dir, ResultsFolderOptions options);
  ~ResultsFolder();
  ResultsFolder(const ResultsFolder&) = delete;
  ResultsFolder& operator=(const ResultsFolder&) = delete;

  const std::filesystem::path& dir() const noexcept { return dir_; }
  /// Where the new run's files are to be written (exists, empty at first).
  const std::filesystem::path& staging() const noexcept { return staging_; }
  /// The earlier run's files (relative names) found when opening; empty when there was none.
  const std::vector<std::string>& earlier_files() const noexcept { return earlier_; }
  /// Stale temporaries and staging folders of dead processes removed when opening.
  const std::vector<std::string>& removed_leftovers() const noexcept { return leftovers_; }

  /// Moves every file of the staging folder into dir(), removes the earlier run's manifest files
  /// not written again, writes the manifest; returns the files now in place (relative names,
  /// sorted). Throws ResultsFolderError (cannot_write) if a move fails; the files not yet moved
  /// stay in the staging folder until the destructor.
  std::vector<std::string> commit();

 private:
  std::filesystem::path file(const char* suffix) const;
  void remove_leftovers();
  void find_earlier_run();
  std::filesystem::path dir_, staging_;
  ResultsFolderOptions options_;
  int lock_fd_ = -1;
  bool has_manifest_ = false;
  bool manifest_unreadable_ = false;  // there, but not a manifest: an earlier run all the same
  std::vector<std::string> earlier_, leftovers_;
};

}  // namespace hyservo
