// `lrod run` end to end on a short simulated stream, then `lrod objects list` and `lrod eval` on
// what it stored: the commands as a user chains them.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "tests/support/child_process.h"
#include "tests/support/run_command.h"

namespace lrod {
namespace {

using testing::LrodBinary;
using testing::ReadWholeFile;
using testing::RunCommand;

namespace fs = std::filesystem;

constexpr char kStream[] = "'sim:kitchen?minutes=0.4&seed=3'";

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("lrod_cli_run_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  return dir;
}

nlohmann::json Objects(const fs::path& dir) {
  const auto r = RunCommand(LrodBinary() + " objects list --json --data-dir " + dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  return nlohmann::json::parse(r.out)["objects"];
}

TEST(CliRun, SameObjectsWithOneAndTwoThreadsAndEvalReadsThem) {
  const fs::path one = FreshDir("one"), two = FreshDir("two");
  const auto r1 = RunCommand(LrodBinary() + " run " + kStream + " --threads 1 --json --data-dir " + one.string() +
                             " --export " + (one / "export").string());
  ASSERT_EQ(r1.exit_code, 0) << r1.err;
  const auto summary = nlohmann::json::parse(r1.out);
  for (const char* key : {"frames_read", "frames_kept", "sequences", "candidates", "partial_models",
                          "objects", "evaluations", "seconds"}) {
    EXPECT_TRUE(summary.contains(key)) << key;
  }
  EXPECT_EQ(summary["frames_read"], 528);  // 0.4 min at 22 fps
  EXPECT_GT(summary["frames_kept"].get<int>(), 0);
  EXPECT_LT(summary["frames_kept"].get<int>(), 528);
  EXPECT_GT(summary["objects"].get<int>(), 0);
  for (const char* key : {"total", "candidates", "local", "local_csg", "global"}) {
    EXPECT_TRUE(summary["seconds"].contains(key)) << key;
  }
  // Building the CSGs is a part of the local step's time.
  EXPECT_GT(summary["seconds"]["local_csg"].get<double>(), 0.0);
  EXPECT_LT(summary["seconds"]["local_csg"].get<double>(), summary["seconds"]["local"].get<double>());
  // Θ0 = motion & seq: every candidate's motion verdict is counted, and app never sees more
  // pairs than seq produced.
  EXPECT_EQ(summary["evaluations"]["motion"], summary["candidates"]);
  EXPECT_LE(summary["evaluations"]["app"].get<int>(), summary["evaluations"]["seq"].get<int>());

  // --verbose logs to stderr: stdout stays one JSON object.
  const auto r2 = RunCommand(LrodBinary() + " run " + kStream + " --threads 2 --json --verbose --data-dir " +
                             two.string() + " --export " + (two / "export").string());
  ASSERT_EQ(r2.exit_code, 0) << r2.err;
  EXPECT_EQ(nlohmann::json::parse(r2.out)["objects"], summary["objects"]);
  EXPECT_NE(r2.err.find("global step begins"), std::string::npos) << r2.err;
  EXPECT_EQ(Objects(one), Objects(two));
  // The models themselves and the candidate masks, byte for byte, in what both runs exported.
  for (const auto& o : Objects(one)) {
    const std::string ply = o["ply"];
    EXPECT_EQ(ReadWholeFile(one / "export" / ply), ReadWholeFile(two / "export" / ply)) << ply;
  }
  EXPECT_EQ(ReadWholeFile(one / "export" / "candidates.jsonl"), ReadWholeFile(two / "export" / "candidates.jsonl"));
  EXPECT_TRUE(fs::exists(two / "export" / "catalog.json"));
  const auto eval_export = RunCommand(LrodBinary() + " eval --json --gt " + kStream + " --data-dir " +
                                      (two / "export").string());
  ASSERT_EQ(eval_export.exit_code, 0) << eval_export.err;

  const auto listed = Objects(one);
  ASSERT_EQ(listed.size(), summary["objects"].get<size_t>());
  EXPECT_EQ(listed[0]["centroid"].size(), 3u);
  EXPECT_EQ(listed[0]["size"].size(), 3u);

  const auto eval = RunCommand(LrodBinary() + " eval --json --gt " + kStream + " --data-dir " + one.string());
  ASSERT_EQ(eval.exit_code, 0) << eval.err;
  const auto report = nlohmann::json::parse(eval.out);
  EXPECT_EQ(report["models"], summary["objects"]);
  // Candidates are segments of one object almost always (they were 100% pure on mOSD).
  EXPECT_GT(report["candidate_purity"].get<double>(), 0.8);
  // The same models from the store and from the exported folder.
  EXPECT_EQ(nlohmann::json::parse(eval_export.out)["avg_f1"], report["avg_f1"]);

  // Objects persist: a second run on the same store reuses the stored frames (nothing new is
  // ingested) and adds its objects to the first run's.
  const auto again = RunCommand(LrodBinary() + " run " + kStream + " --json --data-dir " + one.string());
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const auto second = nlohmann::json::parse(again.out);
  EXPECT_EQ(second["job_id"], 2);
  EXPECT_EQ(second["objects"], summary["objects"]);
  EXPECT_EQ(Objects(one).size(), 2 * summary["objects"].get<size_t>());
  fs::remove_all(one);
  fs::remove_all(two);
}

// The job follows the ingest; when the ingest fails (corrupt PNGs) the run fails naming a
// file and cancels its job, so that a later run of the mended stream on the same store holds
// only its own objects (a job left waiting would take that ingest as its own).
TEST(CliRun, FailedIngestCancelsItsJob) {
  const fs::path data = FreshDir("tum"), store = FreshDir("store");
  const auto sim = RunCommand(LrodBinary() + " sim --preset kitchen --minutes 0.15 --seed 3 --out " + data.string());
  ASSERT_EQ(sim.exit_code, 0) << sim.err;
  std::vector<fs::path> depth;
  for (const auto& e : fs::directory_iterator(data / "depth")) depth.push_back(e.path());
  std::sort(depth.begin(), depth.end());
  ASSERT_EQ(depth.size(), 198u);
  // Every depth image from frame 120 on is corrupt: the first kept one among them stops the
  // ingest after the first sequences were stored.
  std::vector<std::string> good;
  for (size_t i = 120; i < depth.size(); ++i) {
    good.push_back(ReadWholeFile(depth[i]));
    std::ofstream(depth[i], std::ios::binary) << "not a png";
  }
  const std::string run = LrodBinary() + " run " + data.string() + " --stream s --json --data-dir " + store.string();
  const auto failed = RunCommand(run);
  EXPECT_NE(failed.exit_code, 0);
  EXPECT_NE(failed.err.find("depth/"), std::string::npos) << failed.err;
  for (size_t i = 120; i < depth.size(); ++i) std::ofstream(depth[i], std::ios::binary) << good[i - 120];
  const auto mended = RunCommand(run);
  ASSERT_EQ(mended.exit_code, 0) << mended.err;
  EXPECT_EQ(nlohmann::json::parse(mended.out)["job_id"], 2);
  const auto objects = Objects(store);
  EXPECT_FALSE(objects.empty());
  for (const auto& o : objects) EXPECT_EQ(o["job_id"], 2) << o.dump();
  fs::remove_all(data);
  fs::remove_all(store);
}

// Runs kitchen 1 min seed 3 once cleanly, then again into another folder with `killed_flags`
// and kill -9 (nothing to clean up) as soon as its log shows `kill_at`, before any global step;
// then a third run with `rerun_flags` over the killed one's folder. That run must resume job 1, say
// `resumed_says` on stderr, and leave the objects of the clean run.
void ExpectKilledRunFinishedByTheNext(const std::string& name, const std::vector<std::string>& killed_flags,
                                      const std::string& kill_at, const std::string& rerun_flags,
                                      const std::string& resumed_says) {
  constexpr char kLonger[] = "sim:kitchen?minutes=1&seed=3";
  const fs::path clean = FreshDir(name + "-clean"), cut = FreshDir(name + "-cut"), log = FreshDir(name + ".log");
  const auto whole = RunCommand(LrodBinary() + " run '" + kLonger + "' --json --data-dir " + clean.string());
  ASSERT_EQ(whole.exit_code, 0) << whole.err;
  {
    testing::ChildProcess killed;
    std::vector<std::string> argv = {LrodBinary(), "run", kLonger};
    argv.insert(argv.end(), killed_flags.begin(), killed_flags.end());
    argv.insert(argv.end(), {"--verbose", "--data-dir", cut.string()});
    ASSERT_TRUE(killed.Start(argv, log));
    ASSERT_TRUE(killed.WaitForLog(kill_at, std::chrono::seconds(120)).has_value()) << killed.Log();
    killed.Kill(SIGKILL);
    ASSERT_TRUE(killed.Wait(std::chrono::seconds(30)).has_value());
    ASSERT_EQ(killed.Log().find("global step begins"), std::string::npos) << "killed too late";
  }
  const auto resumed =
      RunCommand(LrodBinary() + " run '" + kLonger + "' " + rerun_flags + " --json --data-dir " + cut.string());
  ASSERT_EQ(resumed.exit_code, 0) << resumed.err;
  EXPECT_EQ(nlohmann::json::parse(resumed.out)["job_id"], 1);
  EXPECT_NE(resumed.err.find(resumed_says), std::string::npos) << resumed.err;
  EXPECT_EQ(Objects(cut), Objects(clean));
  fs::remove_all(clean);
  fs::remove_all(cut);
  fs::remove(log);
}

// A run killed during its ingest left its job following the stream; the next run (other
// thread count, same configuration) resumes the ingest and that job. The first sequence's task
// in the log means the ingest is a few seconds from its end.
TEST(CliRun, KilledRunIsResumedByTheNext) {
  ExpectKilledRunFinishedByTheNext("during", {}, "more tasks from the ingest", "--threads 1", "resuming job 1");
}

// A run killed after its ingest, while its worker was still on the sequences (one thread: the
// worker is seconds behind the ingest when it ends), left a job that needs no more frames; the
// next run's ingest stores none, so it finishes that job instead of adding a second one.
TEST(CliRun, RunKilledAfterItsIngestIsFinishedByTheNext) {
  ExpectKilledRunFinishedByTheNext("after", {"--threads", "1"}, "ingest finished", "",
                                   "resuming job 1, which an interrupted run left unfinished after its ingest");
}

TEST(CliRun, PrintConfigShowsThePapersDefaults) {
  const auto r = RunCommand(LrodBinary() + " run --print-config");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto config = nlohmann::json::parse(r.out);
  EXPECT_EQ(config["local"]["expression"], "motion & seq & support & static & size & shape & app & shape3d");
  EXPECT_EQ(config["global"]["expression"], "objectness & static & size & shape & (app & shape3d | static & static & static)");
  EXPECT_EQ(config["motion"]["max_sequence_length"], 50);
  EXPECT_EQ(config["local"]["csg"]["p_min"], 0.5);
  EXPECT_EQ(config["global"]["constraint_options"]["app"]["bins"], 10);
}

TEST(CliRun, BadInputIsAUsageErrorNamingIt) {
  const auto missing = RunCommand(LrodBinary() + " run /nonexistent/stream --data-dir /tmp/x");
  EXPECT_EQ(missing.exit_code, 3);  // NOT_FOUND
  EXPECT_NE(missing.err.find("/nonexistent/stream"), std::string::npos) << missing.err;
  const auto bad_expr = RunCommand(LrodBinary() + " run " + kStream + " --constraints 'motion & &'");
  EXPECT_EQ(bad_expr.exit_code, 2);
  EXPECT_NE(bad_expr.err.find("column"), std::string::npos) << bad_expr.err;
  const fs::path config = FreshDir("config.json");
  { std::ofstream(config) << R"({"motion": {"gamma_min": -1}})"; }
  const auto bad_config = RunCommand(LrodBinary() + " run " + kStream + " --config " + config.string());
  EXPECT_EQ(bad_config.exit_code, 2);
  EXPECT_NE(bad_config.err.find("gamma_min"), std::string::npos) << bad_config.err;
  // A generator option is checked before anything is ingested.
  { std::ofstream(config) << R"({"generator_options": {"min_cut_rise": -1}})"; }
  const fs::path data_dir = FreshDir("bad-generator-options");
  const auto bad_generator = RunCommand(LrodBinary() + " run " + kStream + " --config " +
                                        config.string() + " --data-dir " + data_dir.string());
  EXPECT_EQ(bad_generator.exit_code, 2);
  EXPECT_NE(bad_generator.err.find("min_cut_rise"), std::string::npos) << bad_generator.err;
  EXPECT_EQ(bad_generator.err.find("task"), std::string::npos) << bad_generator.err;
  EXPECT_FALSE(fs::exists(data_dir / "store")) << "it ingested before failing";
  // A misspelt step option is refused, not silently left at its default.
  for (const char* typo : {R"({"local": {"drop_hovering_flat_part": false}})",
                           R"({"global": {"join_dropped_pmin": 0.5}})"}) {
    { std::ofstream(config) << typo; }
    const auto misspelt = RunCommand(LrodBinary() + " run " + kStream + " --config " + config.string());
    EXPECT_EQ(misspelt.exit_code, 2) << typo;
    EXPECT_NE(misspelt.err.find("unknown field"), std::string::npos) << misspelt.err;
  }
  fs::remove(config);
}

}  // namespace
}  // namespace lrod
