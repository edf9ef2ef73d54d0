// The client commands as a user runs them: usage errors, --help, an unreachable coordinator,
// `lrod objects` on a results folder with filters, and every cluster command against a fake
// coordinator served from this test process.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <mutex>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <nlohmann/json.hpp>

#include "proto/grpc_util.h"
#include "proto/lrod.grpc.pb.h"
#include "proto/object_filter.h"
#include "results/ply.h"
#include "results/results.h"
#include "tests/support/run_command.h"

namespace lrod {
namespace {

using testing::LrodBinary;
using testing::ReadWholeFile;
using testing::RunCommand;
namespace fs = std::filesystem;

// Nothing listens on port 1 of the loopback interface.
constexpr char kNowhere[] = "127.0.0.1:1";

v1::ObjectSummary Summary(uint64_t id, double longest, std::array<uint32_t, 3> color, double x) {
  v1::ObjectSummary o;
  o.set_object_id(id);
  o.set_job_id(1);
  for (double c : {x, 0.0, 0.5}) o.add_centroid(c);
  for (double s : {longest, longest / 2, longest / 4}) o.add_size(s);
  for (uint32_t c : color) o.add_color(c);
  o.set_candidates(5);
  o.set_first_seen(1.0);
  o.set_last_seen(2.0);
  o.add_streams("kitchen");
  return o;
}

class FakeCoordinator final : public v1::Coordinator::Service {
 public:
  grpc::Status SubmitJob(grpc::ServerContext*, const v1::SubmitJobRequest* request,
                         v1::SubmitJobReply* reply) override {
    std::lock_guard<std::mutex> lock(mutex);
    submitted = *request;
    reply->set_job_id(42);
    return grpc::Status::OK;
  }
  grpc::Status GetJob(grpc::ServerContext*, const v1::JobRequest* request,
                      v1::JobStatus* reply) override {
    if (request->job_id() != 1 && request->job_id() != 2) {
      return grpc::Status(grpc::StatusCode::NOT_FOUND, "no job " + std::to_string(request->job_id()));
    }
    *reply = Job(request->job_id(), v1::JOB_STATE_RUNNING);
    return grpc::Status::OK;
  }
  // Job 1 succeeds, job 2 fails, after two updates each.
  grpc::Status WatchJob(grpc::ServerContext*, const v1::JobRequest* request,
                        grpc::ServerWriter<v1::JobStatus>* writer) override {
    writer->Write(Job(request->job_id(), v1::JOB_STATE_QUEUED));
    writer->Write(Job(request->job_id(), v1::JOB_STATE_RUNNING));
    v1::JobStatus last = Job(request->job_id(), request->job_id() == 1 ? v1::JOB_STATE_SUCCEEDED
                                                                       : v1::JOB_STATE_FAILED);
    if (request->job_id() == 2) last.set_error("task 3 (stream kitchen, sequence 2): worker died 3 times");
    writer->Write(last);
    return grpc::Status::OK;
  }
  grpc::Status CancelJob(grpc::ServerContext*, const v1::JobRequest* request,
                         v1::JobStatus* reply) override {
    *reply = Job(request->job_id(), v1::JOB_STATE_CANCELLED);
    return grpc::Status::OK;
  }
  grpc::Status ListJobs(grpc::ServerContext*, const v1::ListJobsRequest*,
                        v1::ListJobsReply* reply) override {
    *reply->add_jobs() = Job(1, v1::JOB_STATE_SUCCEEDED);
    *reply->add_jobs() = Job(2, v1::JOB_STATE_FAILED);
    return grpc::Status::OK;
  }
  grpc::Status ListObjects(grpc::ServerContext*, const v1::ListObjectsRequest* request,
                           v1::ListObjectsReply* reply) override {
    if (auto s = wire::ValidateObjectFilter(request->filter()); !s.ok()) return wire::ToGrpc(s);
    for (const auto& o : {Summary(1, 0.1, {200, 30, 30}, 0.0), Summary(2, 0.3, {30, 70, 190}, 1.0)}) {
      if (wire::ObjectMatches(o, request->filter())) *reply->add_objects() = o;
    }
    return grpc::Status::OK;
  }
  grpc::Status ExportObject(grpc::ServerContext*, const v1::ObjectRequest* request,
                            grpc::ServerWriter<v1::ExportChunk>* writer) override {
    if (request->object_id() != 1) return grpc::Status(grpc::StatusCode::NOT_FOUND, "no object");
    for (const char* piece : {"ply\n", "format binary_little_endian 1.0\n", "end_header\n"}) {
      v1::ExportChunk chunk;
      chunk.set_data(piece);
      writer->Write(chunk);
    }
    return grpc::Status::OK;
  }

  grpc::Status Ingest(grpc::ServerContext*, grpc::ServerReader<v1::IngestRequest>* reader,
                      v1::IngestReply* reply) override {
    std::lock_guard<std::mutex> lock(mutex);
    v1::IngestRequest request;
    ingested.clear();
    while (reader->Read(&request)) ingested.push_back(request);
    reply->set_stream(ingested.empty() ? "" : ingested[0].header().stream());
    reply->set_frames_received(ingested.size() - 1);
    reply->set_frames_durable(ingested.size() - 1);
    reply->set_sequences_total(1);
    return grpc::Status::OK;
  }

  static v1::JobStatus Job(uint64_t id, v1::JobState state) {
    v1::JobStatus s;
    s.set_job_id(id);
    s.set_state(state);
    s.add_streams("kitchen");
    s.set_tasks_total(4);
    s.set_tasks_done(state == v1::JOB_STATE_SUCCEEDED ? 4 : 2);
    return s;
  }

  std::mutex mutex;
  v1::SubmitJobRequest submitted;
  std::vector<v1::IngestRequest> ingested;
};

class CliCluster : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    wire::ConfigureServerBuilder(builder);
    int port = 0;
    builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    ASSERT_GT(port, 0);
    address_ = "127.0.0.1:" + std::to_string(port);
  }
  void TearDown() override { server_->Shutdown(); }
  std::string Lrod(const std::string& args) const {
    return LrodBinary() + " " + args + " --coordinator " + address_;
  }

  FakeCoordinator service_;
  std::unique_ptr<grpc::Server> server_;
  std::string address_;
};

TEST(CliClusterUsage, ObjectsNeedsExactlyOneSource) {
  for (const char* sub : {"list", "show 1", "export 1 --out /tmp/x.ply"}) {
    const auto neither = RunCommand(LrodBinary() + " objects " + sub);
    EXPECT_EQ(neither.exit_code, 2) << sub;
    EXPECT_NE(neither.err.find("error: no source given: name exactly one of --data-dir DIR"),
              std::string::npos)
        << neither.err;
    const auto both = RunCommand(LrodBinary() + " objects " + sub + " --data-dir /tmp --coordinator " + kNowhere);
    EXPECT_EQ(both.exit_code, 2) << sub;
    EXPECT_NE(both.err.find("error: both --data-dir and --coordinator given"), std::string::npos)
        << both.err;
  }
}

TEST(CliClusterUsage, BadFiltersExitTwoNamingTheFlag) {
  const std::string list = LrodBinary() + " objects list --data-dir /nonexistent ";
  auto r = RunCommand(list + "--box 0,0,0,1,1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: --box must be 6 numbers X0,Y0,Z0,X1,Y1,Z1 (two corners, metres), got 5 in '0,0,0,1,1'\n");
  r = RunCommand(list + "--box 0,0,2,1,1,1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: --box: Z0 (2) is larger than Z1 (1)\n");
  r = RunCommand(list + "--color pink");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--color must be R,G,B"), std::string::npos) << r.err;
  r = RunCommand(list + "--min-size 0.5 --max-size 0.2");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: --min-size (0.5) is larger than --max-size (0.2)\n");
  r = RunCommand(list + "--color-tolerance 10");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(r.err, "error: --color-tolerance needs --color\n");
}

TEST(CliClusterUsage, UnreachableCoordinatorExitsFiveNamingTheAddress) {
  for (const std::string args :
       {"status 3", "status 3 --watch", "jobs", "cancel 3", "submit --streams a,b", "objects list",
        "objects show 1", "objects export 1 --out /tmp/lrod_never.ply",
        "ingest --stream s 'sim:kitchen?minutes=0.01'"}) {
    const auto r = RunCommand(LrodBinary() + " " + args + " --timeout 0.5 --coordinator " + kNowhere);
    EXPECT_EQ(r.exit_code, 5) << args << ": " << r.err;
    EXPECT_NE(r.err.find("error: cannot reach coordinator at 127.0.0.1:1"), std::string::npos)
        << args << ": " << r.err;
  }
  EXPECT_FALSE(fs::exists("/tmp/lrod_never.ply"));
}

TEST(CliClusterUsage, EveryCommandExplainsItself) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"ingest", "Idempotent"},       {"submit", "--streams"},   {"status", "--watch"},
      {"jobs", "--json"},             {"cancel", "JOB"},         {"objects list", "--box"},
      {"objects list", "--coordinator"}, {"objects show", "--data-dir"},
      {"objects export", "--out"}};
  for (const auto& [command, expected] : cases) {
    const auto r = RunCommand(LrodBinary() + " " + command + " --help");
    EXPECT_EQ(r.exit_code, 0) << command;
    EXPECT_NE(r.out.find(expected), std::string::npos) << command << ":\n" << r.out;
  }
}

TEST(CliClusterUsage, IngestChecksItsArgumentsBeforeConnecting) {
  auto r = RunCommand(LrodBinary() + " ingest --coordinator " + kNowhere +
                      " --stream 'bad name' sim:kitchen?minutes=0.01");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--stream must be 1 to 64 characters"), std::string::npos) << r.err;
  r = RunCommand(LrodBinary() + " ingest --coordinator " + kNowhere +
                 " --stream s --frame-encoding jpeg sim:kitchen?minutes=0.01");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--frame-encoding must be raw or png, got 'jpeg'"), std::string::npos) << r.err;
  r = RunCommand(LrodBinary() + " ingest --coordinator " + kNowhere + " --stream s /nonexistent/data");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  r = RunCommand(LrodBinary() + " submit --coordinator " + kNowhere +
                 " --streams a --config /nonexistent.json");
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("/nonexistent.json"), std::string::npos) << r.err;
}

// A results folder with two objects: 1 small and red at x = 0, 2 large and blue at x = 1.
fs::path WriteFolder() {
  const fs::path dir = fs::temp_directory_path() / ("lrod_cli_cluster_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  results::RunResults r;
  for (uint64_t id : {1, 2}) {
    results::ObjectRecord o;
    o.id = id;
    o.partial_models = 1;
    o.centroid = {id == 1 ? 0.0 : 1.0, 0.0, 0.5};
    o.size = Eigen::Vector3d::Constant(id == 1 ? 0.1 : 0.3);
    o.first_seen = 1.0 * id;
    o.last_seen = 2.0 * id;
    const std::array<uint8_t, 3> rgb = id == 1 ? std::array<uint8_t, 3>{200, 30, 30}
                                               : std::array<uint8_t, 3>{30, 70, 190};
    o.cloud.points = {{0, 0, 0}, {0.1f, 0, 0}};
    o.cloud.colors = {rgb, rgb};
    r.objects.push_back(o);
  }
  EXPECT_TRUE(results::WriteResults(r, dir.string()).ok());
  return dir;
}

// The ids a `--json` list printed; the command must succeed.
std::vector<uint64_t> Ids(const testing::CommandResult& r) {
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::vector<uint64_t> ids;
  if (r.exit_code != 0) return ids;
  const nlohmann::json listed = nlohmann::json::parse(r.out);
  for (const auto& o : listed["objects"]) ids.push_back(o["id"]);
  return ids;
}

TEST(CliObjectsLocal, FiltersAndJsonOnAResultsFolder) {
  const fs::path dir = WriteFolder();
  const std::string list = LrodBinary() + " objects list --json --data-dir " + dir.string();
  auto r = RunCommand(list);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto all = nlohmann::json::parse(r.out);
  EXPECT_EQ(all["data_dir"], dir.string());
  ASSERT_EQ(all["objects"].size(), 2u);
  const auto& first = all["objects"][0];
  EXPECT_EQ(first["id"], 1);
  EXPECT_EQ(first["centroid"], nlohmann::json({0.0, 0.0, 0.5}));
  EXPECT_EQ(first["size"], nlohmann::json({0.1, 0.1, 0.1}));
  EXPECT_EQ(first["color"], nlohmann::json({200, 30, 30}));
  EXPECT_EQ(first["ply"], "objects/object_000001.ply");
  EXPECT_FALSE(first.contains("job_id"));

  EXPECT_EQ(Ids(RunCommand(list + " --max-size 0.1")), std::vector<uint64_t>{1});
  EXPECT_EQ(Ids(RunCommand(list + " --min-size 0.2")), std::vector<uint64_t>{2});
  EXPECT_EQ(Ids(RunCommand(list + " --color red")), std::vector<uint64_t>{1});
  EXPECT_EQ(Ids(RunCommand(list + " --color blue")), std::vector<uint64_t>{2});
  EXPECT_EQ(Ids(RunCommand(list + " --color 200,30,90 --color-tolerance 59")), std::vector<uint64_t>{});
  EXPECT_EQ(Ids(RunCommand(list + " --color 200,30,90 --color-tolerance 60")), std::vector<uint64_t>{1});
  EXPECT_EQ(Ids(RunCommand(list + " --box 0.5,-1,0,2,1,1")), std::vector<uint64_t>{2});
  EXPECT_EQ(Ids(RunCommand(list + " --seen-after 3")), std::vector<uint64_t>{2});
  EXPECT_EQ(Ids(RunCommand(list + " --seen-before 1.5")), std::vector<uint64_t>{1});

  r = RunCommand(list + " --stream kitchen");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("has no streams or jobs"), std::string::npos) << r.err;

  r = RunCommand(LrodBinary() + " objects list --data-dir " + dir.string() + " --color red");
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("1 of 2 objects in"), std::string::npos) << r.out;

  const fs::path ply = dir / "exported.ply";
  r = RunCommand(LrodBinary() + " objects export 2 --data-dir " + dir.string() + " --out " + ply.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto exported = results::ReadPly(ply.string());
  const auto stored = results::ReadPly((dir / "objects/object_000002.ply").string());
  ASSERT_TRUE(exported.ok() && stored.ok());
  EXPECT_EQ(exported->points, stored->points);
  EXPECT_EQ(exported->colors, stored->colors);
  r = RunCommand(LrodBinary() + " objects show 9 --data-dir " + dir.string());
  EXPECT_EQ(r.exit_code, 3);
  fs::remove_all(dir);
}

TEST_F(CliCluster, SubmitSendsTheRequestAndPrintsTheJobId) {
  const fs::path config = fs::temp_directory_path() / ("lrod_cli_cluster_cfg_" + std::to_string(::getpid()) + ".json");
  { std::ofstream(config) << R"({"motion": {"gamma_min": 0.1}})"; }
  const auto r = RunCommand(Lrod("submit --streams kitchen,office --constraints 'motion & seq' "
                                 "--max-attempts 5 --json --config " + config.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out), nlohmann::json({{"job_id", 42}}));
  std::lock_guard<std::mutex> lock(service_.mutex);
  ASSERT_EQ(service_.submitted.streams_size(), 2);
  EXPECT_EQ(service_.submitted.streams(1), "office");
  EXPECT_EQ(service_.submitted.constraints(), "motion & seq");
  EXPECT_EQ(service_.submitted.max_attempts(), 5u);
  EXPECT_FALSE(service_.submitted.follow());
  EXPECT_EQ(nlohmann::json::parse(service_.submitted.config_json()),
            nlohmann::json::parse(R"({"motion": {"gamma_min": 0.1}})"));
  fs::remove(config);

  const fs::path bad = config.string() + ".bad";
  { std::ofstream(bad) << R"({"motion": {"gamma_min": "fast"}})"; }
  const auto refused = RunCommand(Lrod("submit --streams kitchen --config " + bad.string()));
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find(bad.string() + ": "), std::string::npos) << refused.err;
  fs::remove(bad);
}

TEST_F(CliCluster, SubmitFollowAsksForAFollowingJob) {
  const auto r = RunCommand(Lrod("submit --streams kitchen --follow"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::lock_guard<std::mutex> lock(service_.mutex);
  EXPECT_TRUE(service_.submitted.follow());
}

TEST_F(CliCluster, IngestSendsTheStreamAndPrintsTheReply) {
  const fs::path config = fs::temp_directory_path() / ("lrod_cli_ingest_cfg_" + std::to_string(::getpid()) + ".json");
  { std::ofstream(config) << R"({"motion": {"gamma_min": 0.1}})"; }
  const auto r = RunCommand(Lrod("ingest --stream day-1 'sim:kitchen?minutes=0.02&seed=1' --json --config " +
                                 config.string()));
  fs::remove(config);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto reply = nlohmann::json::parse(r.out);
  std::lock_guard<std::mutex> lock(service_.mutex);
  ASSERT_GT(service_.ingested.size(), 10u);
  EXPECT_EQ(service_.ingested[0].header().stream(), "day-1");
  EXPECT_EQ(nlohmann::json::parse(service_.ingested[0].header().motion_options_json())["gamma_min"], 0.1);
  EXPECT_EQ(reply["stream"], "day-1");
  EXPECT_EQ(reply["frames_received"], service_.ingested.size() - 1);
  for (const char* key : {"frames_durable", "frames_duplicate", "frames_kept", "sequences_closed",
                          "sequences_total"}) {
    EXPECT_TRUE(reply.contains(key)) << key;
  }
  EXPECT_TRUE(service_.ingested.back().has_frame());
  EXPECT_EQ(service_.ingested.back().frame().index(), service_.ingested.size() - 2);
  // Images travel as raw pixels unless --frame-encoding png.
  size_t with_images = 0;
  for (const auto& message : service_.ingested) {
    if (!message.has_frame() || message.frame().color().empty()) continue;
    ++with_images;
    EXPECT_EQ(message.frame().encoding(), v1::IMAGE_ENCODING_RAW);
    EXPECT_EQ(message.frame().color().size(), 640u * 480u * 3u);
  }
  EXPECT_GT(with_images, 0u);
}

TEST_F(CliCluster, StatusWatchAndJobs) {
  auto r = RunCommand(Lrod("status 1 --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["state"], "RUNNING");
  r = RunCommand(Lrod("status 7"));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_EQ(r.err, "error: no job 7\n");

  r = RunCommand(Lrod("status 1 --watch --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["state"], "SUCCEEDED");
  EXPECT_EQ(j["tasks_done"], 4);

  r = RunCommand(Lrod("status 2 --watch --json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(nlohmann::json::parse(r.out)["state"], "FAILED");
  EXPECT_EQ(r.err, "error: job 2 failed: task 3 (stream kitchen, sequence 2): worker died 3 times\n");

  r = RunCommand(Lrod("cancel 1 --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["state"], "CANCELLED");

  r = RunCommand(Lrod("jobs --json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["jobs"].size(), 2u);
  EXPECT_EQ(j["jobs"][1]["state"], "FAILED");
  r = RunCommand(Lrod("jobs"));
  EXPECT_NE(r.out.find("SUCCEEDED"), std::string::npos) << r.out;
}

TEST_F(CliCluster, ObjectsFromTheCoordinator) {
  auto r = RunCommand(Lrod("objects list --json --color red"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["objects"].size(), 1u);
  EXPECT_EQ(j["objects"][0]["id"], 1);
  EXPECT_EQ(j["objects"][0]["job_id"], 1);
  EXPECT_EQ(j["objects"][0]["streams"], nlohmann::json({"kitchen"}));
  EXPECT_EQ(Ids(RunCommand(Lrod("objects list --json --min-size 0.2 --stream kitchen"))),
            std::vector<uint64_t>{2});
  EXPECT_EQ(Ids(RunCommand(Lrod("objects list --json --job 9"))), std::vector<uint64_t>{});

  const fs::path out = fs::temp_directory_path() / ("lrod_cli_cluster_" + std::to_string(::getpid()) + ".ply");
  r = RunCommand(Lrod("objects export 1 --out " + out.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(ReadWholeFile(out), "ply\nformat binary_little_endian 1.0\nend_header\n");
  EXPECT_FALSE(fs::exists(out.string() + ".lrod-tmp"));
  fs::remove(out);
  r = RunCommand(Lrod("objects export 5 --out " + out.string()));
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_FALSE(fs::exists(out));
  EXPECT_FALSE(fs::exists(out.string() + ".lrod-tmp"));
}

}  // namespace
}  // namespace lrod
