// The results folder: an earlier run survives a refused, failed or second writer; --force removes
// only what hyservo's manifest lists; leftovers of dead processes are removed; a file that
// must not exist is never replaced.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "hyservo/io/output.hpp"
#include "hyservo/io/results_folder.hpp"

namespace {

namespace fs = std::filesystem;
using hyservo::ResultsFolder;
using hyservo::ResultsFolderError;
using hyservo::ResultsFolderOptions;

fs::path fresh_folder(const std::string& name) {
  const fs::path d =
      fs::temp_directory_path() / ("hyservo-rf-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

void put(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

std::string get(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

ResultsFolderOptions run_options(bool replace) {
  return {replace, "run", "", {"*.csv", "summary.json"}};
}

// A run of hyservo into `dir` that writes `files` with `text`.
void committed_run(const fs::path& dir, const std::vector<std::string>& files,
                   const std::string& text, bool replace = true) {
  ResultsFolder f(dir, run_options(replace));
  for (const auto& name : files) put(f.staging() / name, text);
  f.commit();
}

// A PID that was running a moment ago and is not now.
long dead_pid() {
  const pid_t child = ::fork();
  if (child == 0) ::_exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

TEST(ResultsFolder, ReplaceRemovesOnlyWhatTheManifestListsAndKeepsUsersFiles) {
  const fs::path d = fresh_folder("replace");
  put(d / "mine.csv", "user");
  put(d / "figures" / "p.png", "figure");
  committed_run(d, {"srise.csv", "rise.csv", "summary.json"}, "one");
  committed_run(d, {"srise.csv", "summary.json"}, "two");
  EXPECT_EQ(get(d / "mine.csv"), "user");
  EXPECT_EQ(get(d / "figures" / "p.png"), "figure");
  EXPECT_EQ(get(d / "srise.csv"), "two");
  EXPECT_EQ(get(d / "summary.json"), "two");
  EXPECT_FALSE(fs::exists(d / "rise.csv")) << "the earlier run's file not written again";
  const auto manifest = nlohmann::json::parse(get(d / ".hyservo.manifest.json"));
  EXPECT_EQ(manifest.at("files"), nlohmann::json::array({"srise.csv", "summary.json"}));
  fs::remove_all(d);
}

TEST(ResultsFolder, AnEarlierRunIsRefusedWithoutReplaceAndNothingChanges) {
  const fs::path d = fresh_folder("refuse");
  committed_run(d, {"srise.csv", "summary.json"}, "one");
  try {
    ResultsFolder f(d, run_options(false));
    FAIL() << "an earlier run was not refused";
  } catch (const ResultsFolderError& e) {
    EXPECT_EQ(e.kind(), ResultsFolderError::Kind::earlier_run);
    EXPECT_NE(std::string(e.what()).find("holds an earlier run (srise.csv and 1 more)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_EQ(get(d / "srise.csv"), "one");
  fs::remove_all(d);
}

TEST(ResultsFolder, AnUncommittedRunLeavesTheEarlierOneUntouched) {
  const fs::path d = fresh_folder("uncommitted");
  committed_run(d, {"srise.csv", "summary.json"}, "one");
  fs::path staging;
  {
    ResultsFolder f(d, run_options(true));
    staging = f.staging();
    put(f.staging() / "srise.csv", "half of a failed run");
    // destroyed without commit(): a refused value, an exception, a signal
  }
  EXPECT_FALSE(fs::exists(staging));
  EXPECT_EQ(get(d / "srise.csv"), "one");
  EXPECT_EQ(get(d / "summary.json"), "one");
  fs::remove_all(d);
}

TEST(ResultsFolder, ASecondWriterIsRefusedAtOnceNamingTheHolder) {
  const fs::path d = fresh_folder("busy");
  ResultsFolder first(d, run_options(true));
  try {
    ResultsFolder second(d, run_options(true));
    FAIL() << "a second writer was let in";
  } catch (const ResultsFolderError& e) {
    EXPECT_EQ(e.kind(), ResultsFolderError::Kind::busy);
    EXPECT_NE(std::string(e.what()).find("PID " + std::to_string(::getpid()) + ", hyservo run"),
              std::string::npos)
        << e.what();
  }
  // A shard's own output is a different set: shards of one study share the folder.
  ResultsFolder shard(d, {false, "montecarlo", "-partial-1-of-2", {"partial-1-of-2.json"}});
  EXPECT_TRUE(fs::is_directory(shard.staging()));
  fs::remove_all(d);
}

// A manifest that is empty, not JSON or has no list of files is an earlier run all the same
// (it turned the check off: a run without --force overwrote the earlier results).
TEST(ResultsFolder, AManifestThatCannotBeReadIsAnEarlierRun) {
  for (const char* text : {"", "not json", "{\"files\": 3}", "[]"}) {
    const fs::path d = fresh_folder("bad-manifest");
    committed_run(d, {"srise.csv", "summary.json"}, "one");
    put(d / ".hyservo.manifest.json", text);
    try {
      ResultsFolder f(d, run_options(false));
      ADD_FAILURE() << "'" << text << "' was not refused";
    } catch (const ResultsFolderError& e) {
      EXPECT_EQ(e.kind(), ResultsFolderError::Kind::earlier_run) << text;
      EXPECT_NE(std::string(e.what()).find("list of files that cannot be read"), std::string::npos)
          << e.what();
    }
    EXPECT_EQ(get(d / "srise.csv"), "one");
    committed_run(d, {"srise.csv"}, "two", true);  // --force replaces by name
    EXPECT_EQ(get(d / "srise.csv"), "two");
    fs::remove_all(d);
  }
}

TEST(ResultsFolder, LeftoversOfDeadProcessesAreRemovedThoseOfLiveOnesKept) {
  const fs::path d = fresh_folder("leftovers");
  const std::string dead = std::to_string(dead_pid());
  const std::string live = std::to_string(::getppid());
  put(d / (".summary.json.7.tmp" + dead), "x");  // temporary_beside()
  put(d / (".hyservo.staging-" + dead) / "srise.csv", "x");
  put(d / (".partial-1-of-4.json.3.tmp" + live), "a shard being written");
  put(d / ".notes.tmpfile", "not a temporary of ours");
  // A user's files whose names only end like ours (issue 45): kept, whatever the PID says.
  put(d / (".notes.tmp" + dead), "the user's");
  put(d / (".drafts.staging-" + dead) / "chapter.tex", "the user's");
  put(d / (".hyservo.staging-" + dead + "x"), "the user's");
  fs::create_directories(d / (".old.3.tmp" + dead));  // a folder, not a temporary file
  ResultsFolder f(d, run_options(false));
  EXPECT_EQ(f.removed_leftovers(),
            (std::vector<std::string>{".hyservo.staging-" + dead, ".summary.json.7.tmp" + dead}));
  EXPECT_FALSE(fs::exists(d / (".summary.json.7.tmp" + dead)));
  EXPECT_TRUE(fs::exists(d / (".partial-1-of-4.json.3.tmp" + live)));
  EXPECT_TRUE(fs::exists(d / ".notes.tmpfile"));
  EXPECT_TRUE(fs::exists(d / (".notes.tmp" + dead)));
  EXPECT_TRUE(fs::exists(d / (".drafts.staging-" + dead) / "chapter.tex"));
  EXPECT_TRUE(fs::exists(d / (".hyservo.staging-" + dead + "x")));
  EXPECT_TRUE(fs::exists(d / (".old.3.tmp" + dead)));
  fs::remove_all(d);
}

TEST(ResultsFolder, AnEditedManifestCannotMakeItRemoveAnythingOutsideTheFolder) {
  const fs::path d = fresh_folder("manifest");
  const fs::path outside = fresh_folder("outside");
  put(outside / "keep.csv", "keep");
  put(d / ".hyservo.manifest.json", R"({"files": ["../)" + outside.filename().string() +
                                        R"(/keep.csv", ")" + (outside / "keep.csv").string() +
                                        R"(", 7]})");
  committed_run(d, {"summary.json"}, "new");
  EXPECT_EQ(get(outside / "keep.csv"), "keep");
  // Through a subfolder that is a symbolic link to the outside, or a link itself (issue 45).
  fs::create_directory_symlink(outside, d / "linked");
  fs::create_symlink(outside / "keep.csv", d / "link.csv");
  put(d / ".hyservo.manifest.json", R"({"files": ["linked/keep.csv", "link.csv"]})");
  committed_run(d, {"summary.json"}, "newer");
  EXPECT_EQ(get(outside / "keep.csv"), "keep");
  EXPECT_TRUE(fs::is_symlink(d / "link.csv"));
  fs::remove_all(d);
  fs::remove_all(outside);
}

TEST(ResultsFolder, AFolderWithoutManifestCountsTheLegacyNamesAndOnlyOverwritesThem) {
  const fs::path d = fresh_folder("legacy");
  put(d / "summary.json", "old");
  put(d / "pid.csv", "old");
  EXPECT_THROW(ResultsFolder(d, run_options(false)), ResultsFolderError);
  committed_run(d, {"summary.json"}, "new");
  EXPECT_EQ(get(d / "summary.json"), "new");
  EXPECT_EQ(get(d / "pid.csv"), "old") << "nothing says hyservo wrote it";
  fs::remove_all(d);
}

TEST(ResultsFolder, AnUnwritableFolderIsAnErrorThatNamesIt) {
  const fs::path d = fresh_folder("unwritable");
  put(d, "a file where the folder should be");
  try {
    ResultsFolder f(d / "sub", run_options(false));
    FAIL();
  } catch (const ResultsFolderError& e) {
    EXPECT_EQ(e.kind(), ResultsFolderError::Kind::cannot_write);
    EXPECT_NE(std::string(e.what()).find((d / "sub").string()), std::string::npos) << e.what();
  }
  fs::remove(d);
}

}  // namespace

// A lock that is a symbolic link is not followed: the file it names keeps its bytes (truncating
// through the link would destroy it), and the error says what is in the way. A lock that is not
// a regular file (a FIFO: opening it for writing would block) is refused at once.
TEST(ResultsFolder, ALockThatIsALinkOrAFifoIsRefusedAndNothingIsTouched) {
  const fs::path d = fresh_folder("lock-link");
  const fs::path outside = fresh_folder("lock-link-target");
  put(outside / "thesis.tex", "my thesis\n");
  fs::create_directories(d);
  fs::create_symlink(outside / "thesis.tex", d / ".hyservo.lock");
  try {
    ResultsFolder f(d, run_options(true));
    FAIL() << "a lock through a symbolic link was taken";
  } catch (const ResultsFolderError& e) {
    EXPECT_EQ(e.kind(), ResultsFolderError::Kind::cannot_write);
    EXPECT_NE(std::string(e.what()).find("is a symbolic link"), std::string::npos) << e.what();
  }
  EXPECT_EQ(get(outside / "thesis.tex"), "my thesis\n");
  fs::remove(d / ".hyservo.lock");
  ASSERT_EQ(::mkfifo((d / ".hyservo.lock").c_str(), 0644), 0);
  try {
    ResultsFolder f(d, run_options(true));
    FAIL() << "a FIFO was taken for the lock";
  } catch (const ResultsFolderError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
  fs::remove_all(outside);
}

// A file that must not exist (excite's --out): a second writer, or a file made while this one
// wrote, was replaced by the rename; now the move refuses and the temporary goes.
TEST(WriteNewFile, NeverReplacesWhatIsThereByThen) {
  const fs::path d = fresh_folder("new-file");
  fs::create_directories(d);
  const fs::path p = d / "u.csv";
  hyservo::write_new_file(p, [](std::ostream& os) { os << "first\n"; });
  EXPECT_EQ(get(p), "first\n");
  std::string message;
  try {
    hyservo::write_new_file(p, [](std::ostream& os) { os << "second\n"; });
  } catch (const std::runtime_error& e) {
    message = e.what();
  }
  EXPECT_EQ(message, p.string() + ": exists (made while this wrote)");
  EXPECT_EQ(get(p), "first\n");
  fs::create_symlink(d / "nowhere", d / "link.csv");  // a dangling link is there too
  EXPECT_THROW(hyservo::write_new_file(d / "link.csv", [](std::ostream& os) { os << "x"; }),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(d / "nowhere"));
  std::size_t entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++entries;
  EXPECT_EQ(entries, 2U);  // u.csv and link.csv: no temporary left
  fs::remove_all(d);
}
