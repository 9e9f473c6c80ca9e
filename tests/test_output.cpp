#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "hyservo/io/json_input.hpp"
#include "hyservo/io/mat_output.hpp"
#include "hyservo/io/output.hpp"
#include "hyservo/io/run.hpp"
#include "hyservo/scenario/scenario.hpp"

using namespace hyservo;
namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

struct TempDir {
  fs::path path = fs::temp_directory_path() / ("hyservo-test-" + std::to_string(::getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

}  // namespace

// Streaming the CSV during the run writes byte for byte what the in-memory series gives, and the
// metrics do not depend on where the samples go.
TEST(CsvFileSink, StreamsExactlyTheInMemoryCsv) {
  const Scenario s =
      load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml");
  SimulationConfig cfg = s.simulation;
  cfg.record_every = 7;
  auto c = make_controller(s, "srise");
  const SimulationResult in_memory =
      simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
  TempDir dir;
  const fs::path file = dir.path / "srise.csv";
  SimulationResult streamed;
  {
    CsvFileSink sink(file);
    streamed = simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg,
                        nullptr, &sink);
    EXPECT_EQ(sink.rows_written(), in_memory.series.rows());
  }
  EXPECT_EQ(streamed.series.rows(), 0u);
  EXPECT_EQ(slurp(file), to_csv(in_memory.series));
  EXPECT_EQ(streamed.metrics.max_abs_error_m, in_memory.metrics.max_abs_error_m);
  EXPECT_EQ(streamed.metrics.rms_error_m, in_memory.metrics.rms_error_m);
}

// A sink that never reaches end() (an exception, an interrupted run) leaves nothing that looks
// like a finished file: neither the file nor its temporary.
TEST(CsvFileSink, AnUnfinishedRunLeavesNoFile) {
  TempDir dir;
  const fs::path file = dir.path / "run.csv";
  {
    CsvFileSink sink(file);
    sink.begin({"time_s", "x"});
    const double row[2] = {0.0, 1.0};
    sink.row(row);
  }
  EXPECT_FALSE(fs::exists(file));
  EXPECT_TRUE(fs::is_empty(dir.path));
  EXPECT_THROW(CsvFileSink(dir.path / "no-such-folder" / "x.csv"), std::runtime_error);
}

TEST(WriteFileAtomically, ReplacesWholeAndLeavesNoTemporary) {
  TempDir dir;
  const fs::path file = dir.path / "summary.json";
  write_file_atomically(file, "first\n");
  write_file_atomically(file, "second\n");
  EXPECT_EQ(slurp(file), "second\n");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator{}), 1);
  EXPECT_THROW(write_file_atomically(dir.path / "missing" / "x", "y"), std::runtime_error);
}

// Written piece by piece: the whole text once done; a writer that throws half way leaves the
// earlier file as it was and no temporary (a study interrupted while writing samples.csv).
// Two threads of one process writing the same file: each write has a temporary of its own, so
// the file is always one writer's whole text, never one writer's text cut by the other's.
TEST(WriteFileAtomically, ThreadsWritingOneFileNeverTearIt) {
  TempDir dir;
  const fs::path file = dir.path / "summary.json";
  auto writer = [&](char letter) {
    for (int round = 0; round < 200; ++round) {
      write_stream_atomically(file, [letter](std::ostream& out) {
        for (int i = 0; i < 64; ++i) out << std::string(1024, letter) << std::flush;
      });
    }
  };
  std::thread a(writer, 'a');
  std::thread b(writer, 'b');
  a.join();
  b.join();
  const std::string text = slurp(file);
  ASSERT_EQ(text.size(), 64u * 1024u);
  EXPECT_TRUE(text == std::string(text.size(), 'a') || text == std::string(text.size(), 'b'));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator{}), 1);
}

TEST(WriteFileAtomically, AStreamedFileAppearsWholeOrNotAtAll) {
  TempDir dir;
  const fs::path file = dir.path / "samples.csv";
  write_stream_atomically(file, [](std::ostream& out) {
    for (int i = 0; i < 1000; ++i) out << i << '\n';
  });
  const std::string whole = slurp(file);
  EXPECT_EQ(whole.substr(0, 6), "0\n1\n2\n");
  EXPECT_EQ(whole.size(), 3890u);  // 10 × 2 + 90 × 3 + 900 × 4 characters
  EXPECT_THROW(write_stream_atomically(file,
                                       [](std::ostream& out) {
                                         out << "partial\n";
                                         throw std::runtime_error("stopped");
                                       }),
               std::runtime_error);
  EXPECT_EQ(slurp(file), whole);
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path), fs::directory_iterator{}), 1);
}

// recorded_samples() and series_columns() are what a run stores: every record_every-th period
// from 0 and the last one, the ten fixed signals and the controller's internals.
TEST(SeriesSize, RecordedSamplesAndColumnsAreWhatARunStores) {
  Scenario s = load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml");
  for (const std::string name : {"srise", "pid"}) {
    for (const int every : {1, 3, 7, 10}) {
      SimulationConfig cfg = s.simulation;
      cfg.horizon_s = 0.2;  // 1000 periods: 7 does not divide it, 10 does
      cfg.record_every = every;
      auto c = make_controller(s, name);
      const SimulationResult r =
          simulate(make_plant(s), s.nominal_parameters, *c, s.trajectory, s.disturbance, cfg);
      EXPECT_EQ(r.series.rows(), recorded_samples(cfg)) << name << " every " << every;
      EXPECT_EQ(r.series.names.size(), series_columns(*c)) << name;
      cfg.record = false;
      EXPECT_EQ(recorded_samples(cfg), 0u);
    }
  }
}

// A .mat output that cannot be held in memory is refused before the first period, with the --every
// that fits, and nothing is written (it was refused only once 2^27 values had been buffered:
// seconds and a gigabyte later).
TEST(SeriesSize, AMatFileThatCannotFitIsRefusedBeforeTheRun) {
  Scenario s = load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml");
  s.simulation.horizon_s = 3000;  // 15 000 001 samples x 12 columns
  RunSettings settings;
  settings.controllers = {"srise"};
  settings.format = SeriesFormat::mat;
  settings.record_every = 1;  // every period (the default would keep at most 20 001 rows)
  TempDir dir;
  try {
    (void)run_scenario(s, settings, dir.path);
    ADD_FAILURE() << "not refused";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("srise.mat would hold 180000012 values (15000001 samples "
                                         "x 12 columns), more than 2^27"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("--every 2 fits"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_empty(dir.path));
  SimulationConfig suggested = s.simulation;  // what it suggests fits, the one below does not
  suggested.record_every = 2;
  EXPECT_LE(recorded_samples(suggested) * 12, MatSeriesBuffer::kMatMaxValues);
  suggested.record_every = 1;
  EXPECT_GT(recorded_samples(suggested) * 12, MatSeriesBuffer::kMatMaxValues);
}

// By default a run keeps at most kDefaultSeriesSteps + 1 rows a controller (every 5th period of a
// 20 s run at 0.2 ms, every period of a 2 s one), and summary.json says what it kept and why.
TEST(SeriesSize, TheDefaultKeepsAtMostTwentyThousandStepsAndSaysSo) {
  SimulationConfig c;
  c.period_s = 2e-4;
  c.horizon_s = 20.0;
  EXPECT_EQ(default_record_every(c), 5);
  c.record_every = default_record_every(c);
  EXPECT_EQ(recorded_samples(c), 20001u);
  c.horizon_s = 2.0;
  EXPECT_EQ(default_record_every(c), 1);
  c.horizon_s = 20.0 + 2e-4;  // 100 001 periods: every 6th
  EXPECT_EQ(default_record_every(c), 6);
  Scenario s = load_scenario(std::string(HYSERVO_SOURCE_DIR) + "/scenarios/consistent-case1.toml");
  RunSettings settings;
  settings.controllers = {"pid"};
  TempDir dir;
  (void)run_scenario(s, settings, dir.path);
  std::ifstream csv(dir.path / "pid.csv");
  std::size_t lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 20002u) << "a header and 20 001 rows";
  std::ifstream in(dir.path / "summary.json");
  const nlohmann::json j = nlohmann::json::parse(in);
  EXPECT_EQ(j["series"]["every"], 5);
  EXPECT_DOUBLE_EQ(j["series"]["interval_s"].get<double>(), 1e-3);
  EXPECT_NE(j["series"]["chosen"].get<std::string>().find("default"), std::string::npos);
}

// JSON from outside is refused past 64 levels before it is parsed (a copy of a document recurses).
TEST(JsonInput, NestingCountsContainersNotStrings) {
  EXPECT_EQ(json_nesting(R"({"a": "[[[{", "b": [[1, {"c": "\"]]"}]]})"), 4);
  EXPECT_EQ(json_nesting("1"), 0);
  const std::string at_limit = std::string(64, '[') + std::string(64, ']');
  EXPECT_EQ(parse_json_input(at_limit).size(), 1u);
  const std::string deeper = "[" + at_limit + "]";
  EXPECT_THROW((void)parse_json_input(deeper), std::invalid_argument);
  EXPECT_TRUE(parse_json_input_or_discarded(deeper).is_discarded());
  EXPECT_TRUE(parse_json_input_or_discarded("[1,").is_discarded());
  EXPECT_THROW((void)parse_json_input("[1,"), nlohmann::json::parse_error);
}
