// The service as users run it: lrod-coordinator and lrod-worker processes on loopback ports,
// driven by the `lrod` client. A cluster gives the objects of the embedded `lrod run`, also
// when a worker or the coordinator is killed with SIGKILL in the middle of a job; stale leases
// cannot commit; duplicate commits change nothing; ListObjects filters.

#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <thread>

#include <grpcpp/grpcpp.h>
#include <nlohmann/json.hpp>

#include "common/build_config.h"
#include "proto/grpc_util.h"
#include "proto/lrod.grpc.pb.h"
#include "tests/support/child_process.h"
#include "tests/support/run_command.h"

namespace lrod {
namespace {

using namespace std::chrono_literals;
using testing::ChildProcess;
using testing::LrodBinary;
using testing::RunCommand;
namespace fs = std::filesystem;

constexpr char kDataset[] = "sim:kitchen?minutes=0.4&seed=3";

std::string Quoted(const std::string& s) { return "'" + s + "'"; }
std::string CoordinatorBinary() { return std::string(LROD_BINARY_DIR) + "/coordinator/lrod-coordinator"; }
std::string WorkerBinary() { return std::string(LROD_BINARY_DIR) + "/worker/lrod-worker"; }

fs::path FreshDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("lrod_cluster_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

nlohmann::json RunJson(const std::string& command) {
  const auto r = RunCommand(command);
  EXPECT_EQ(r.exit_code, 0) << command << "\n" << r.err;
  try {
    return nlohmann::json::parse(r.out);
  } catch (const nlohmann::json::exception&) {
    ADD_FAILURE() << command << " printed no JSON:\n" << r.out << r.err;
    return nlohmann::json::object();
  }
}

// What must agree between two runs: everything of an object but the names of its streams.
struct ObjectKey {
  std::vector<long> centroid_mm, size_mm;
  int64_t candidates, partial_models;
  bool operator==(const ObjectKey&) const = default;
};
std::vector<ObjectKey> Keys(const nlohmann::json& objects) {
  std::vector<ObjectKey> keys;
  for (const auto& o : objects) {
    ObjectKey k;
    for (int i = 0; i < 3; ++i) {
      k.centroid_mm.push_back(std::lround(o["centroid"][i].get<double>() * 1000.0));
      k.size_mm.push_back(std::lround(o["size"][i].get<double>() * 1000.0));
    }
    k.candidates = o["candidates"];
    k.partial_models = o["partial_models"];
    keys.push_back(k);
  }
  return keys;
}

// A coordinator process on a fixed loopback port over `data_dir`.
class Coordinator {
 public:
  Coordinator(fs::path data_dir, int port, double lease_seconds)
      : data_dir_(std::move(data_dir)), port_(port), lease_seconds_(lease_seconds) {}
  // `fault_point`: the LROD_FAULT_POINT it runs with (common/fault_point.h), none when empty.
  void Start(const std::string& fault_point = "") {
    process_ = std::make_unique<ChildProcess>();
    std::vector<std::string> argv = {CoordinatorBinary(), "--listen", address(), "--data-dir", data_dir_.string(),
                                     "--lease-seconds", std::to_string(lease_seconds_)};
    if (!fault_point.empty()) argv.insert(argv.begin(), {"/usr/bin/env", "LROD_FAULT_POINT=" + fault_point});
    ASSERT_TRUE(process_->Start(argv, data_dir_.string() + ".coordinator.log"));
    ASSERT_TRUE(process_->WaitForLog("listening on", 20s).has_value()) << process_->Log();
  }
  std::string address() const { return "127.0.0.1:" + std::to_string(port_); }
  ChildProcess& process() { return *process_; }

 private:
  fs::path data_dir_;
  int port_;
  double lease_seconds_;
  std::unique_ptr<ChildProcess> process_;
};

std::unique_ptr<ChildProcess> StartWorker(const std::string& address, const fs::path& log) {
  auto w = std::make_unique<ChildProcess>();
  EXPECT_TRUE(w->Start({WorkerBinary(), "--coordinator", address, "--threads", "1"}, log));
  return w;
}

class ClusterTest : public ::testing::Test {
 protected:
  // The embedded run every cluster run is compared with.
  static void SetUpTestSuite() {
    const fs::path dir = FreshDir("embedded");
    const auto run = RunJson(LrodBinary() + " run " + Quoted(kDataset) + " --json --data-dir " + dir.string());
    embedded_ = new nlohmann::json(RunJson(LrodBinary() + " objects list --json --data-dir " + dir.string()));
    ASSERT_GT((*embedded_)["objects"].size(), 0u);
    fs::remove_all(dir);
  }
  static void TearDownTestSuite() { delete embedded_; }

  static nlohmann::json* embedded_;
};
nlohmann::json* ClusterTest::embedded_ = nullptr;

nlohmann::json Ingest(const std::string& address, const std::string& stream) {
  return RunJson(LrodBinary() + " ingest --json --coordinator " + address + " --stream " + stream + " " +
                 Quoted(kDataset));
}

uint64_t Submit(const std::string& address, const std::string& stream) {
  return RunJson(LrodBinary() + " submit --json --coordinator " + address + " --streams " + stream)["job_id"];
}

nlohmann::json Watch(const std::string& address, uint64_t job) {
  return RunJson(LrodBinary() + " status --json --watch --coordinator " + address + " " + std::to_string(job));
}

TEST_F(ClusterTest, TwoWorkersGiveTheEmbeddedObjects) {
  const fs::path dir = FreshDir("two");
  Coordinator coordinator(dir / "data", testing::FreeLoopbackPort(), 20.0);
  coordinator.Start();
  auto a = StartWorker(coordinator.address(), dir / "a.log");
  auto b = StartWorker(coordinator.address(), dir / "b.log");
  const auto ingested = Ingest(coordinator.address(), "kitchen");
  EXPECT_EQ(ingested["frames_durable"], 528);
  const uint64_t job = Submit(coordinator.address(), "kitchen");
  const auto status = Watch(coordinator.address(), job);
  EXPECT_EQ(status["state"], "SUCCEEDED") << status.dump();
  const auto objects = RunJson(LrodBinary() + " objects list --json --coordinator " + coordinator.address());
  EXPECT_EQ(Keys(objects["objects"]), Keys((*embedded_)["objects"]));
  // Both workers took part.
  EXPECT_NE(a->Log().find("committed"), std::string::npos) << a->Log();
  EXPECT_NE(b->Log().find("committed"), std::string::npos) << b->Log();

  // ListObjects filters, against filtering the full list here.
  const auto all = objects["objects"];
  const auto big = RunJson(LrodBinary() + " objects list --json --min-size 0.15 --coordinator " + coordinator.address());
  size_t expected_big = 0;
  for (const auto& o : all) {
    const double longest = std::max({o["size"][0].get<double>(), o["size"][1].get<double>(), o["size"][2].get<double>()});
    if (longest >= 0.15) ++expected_big;
  }
  EXPECT_EQ(big["objects"].size(), expected_big);
  const auto& first = all[0];
  const double x = first["centroid"][0], y = first["centroid"][1], z = first["centroid"][2];
  const std::string box = std::to_string(x - 0.01) + "," + std::to_string(y - 0.01) + "," + std::to_string(z - 0.01) +
                          "," + std::to_string(x + 0.01) + "," + std::to_string(y + 0.01) + "," + std::to_string(z + 0.01);
  const auto boxed = RunJson(LrodBinary() + " objects list --json --box " + box + " --coordinator " + coordinator.address());
  ASSERT_GE(boxed["objects"].size(), 1u);
  EXPECT_EQ(boxed["objects"][0]["id"], first["id"]);
  const auto other_stream = RunJson(LrodBinary() + " objects list --json --stream nowhere --coordinator " +
                                    coordinator.address());
  EXPECT_EQ(other_stream["objects"].size(), 0u);

  // SIGTERM: drain and exit 0; the store then answers the same objects without a coordinator.
  coordinator.process().Kill(SIGTERM);
  EXPECT_EQ(coordinator.process().Wait(30s), std::optional<int>(0)) << coordinator.process().Log();
  const auto offline = RunJson(LrodBinary() + " objects list --json --data-dir " + (dir / "data").string());
  EXPECT_EQ(Keys(offline["objects"]), Keys(objects["objects"]));
  a->Kill(SIGKILL);
  b->Kill(SIGKILL);
  fs::remove_all(dir);
}

TEST_F(ClusterTest, KilledWorkerMidJobStillGivesTheSameObjects) {
  const fs::path dir = FreshDir("killworker");
  Coordinator coordinator(dir / "data", testing::FreeLoopbackPort(), 2.0);
  coordinator.Start();
  Ingest(coordinator.address(), "kitchen");
  auto victim = StartWorker(coordinator.address(), dir / "victim.log");
  const uint64_t job = Submit(coordinator.address(), "kitchen");
  ASSERT_TRUE(victim->WaitForLog("task [0-9]+ .*started", 60s).has_value()) << victim->Log();
  victim->Kill(SIGKILL);  // holding a lease
  auto survivor = StartWorker(coordinator.address(), dir / "survivor.log");
  const auto status = Watch(coordinator.address(), job);
  EXPECT_EQ(status["state"], "SUCCEEDED") << status.dump();
  const auto objects = RunJson(LrodBinary() + " objects list --json --coordinator " + coordinator.address());
  EXPECT_EQ(Keys(objects["objects"]), Keys((*embedded_)["objects"]));
  EXPECT_NE(coordinator.process().Log().find("lease expired"), std::string::npos) << coordinator.process().Log();
  survivor->Kill(SIGKILL);
  fs::remove_all(dir);
}

TEST_F(ClusterTest, KilledCoordinatorRestartsAndFinishesTheJob) {
  const fs::path dir = FreshDir("killcoordinator");
  const int port = testing::FreeLoopbackPort();
  Coordinator coordinator(dir / "data", port, 5.0);
  coordinator.Start();
  const auto ingested = Ingest(coordinator.address(), "kitchen");
  auto a = StartWorker(coordinator.address(), dir / "a.log");
  auto b = StartWorker(coordinator.address(), dir / "b.log");
  const uint64_t job = Submit(coordinator.address(), "kitchen");
  // Kill the coordinator as soon as either worker has committed a task.
  bool committed = false;
  for (int i = 0; i < 2400 && !committed; ++i) {
    committed = a->Log().find("committed") != std::string::npos || b->Log().find("committed") != std::string::npos;
    if (!committed) std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(committed) << a->Log() << b->Log();
  coordinator.process().Kill(SIGKILL);
  // Killed in the middle: a task was done, the job was not. Live workers' heartbeats kept
  // every lease (the first heartbeat once came after a default 20 s period, past a 5 s lease).
  ASSERT_EQ(coordinator.process().Log().find("SUCCEEDED"), std::string::npos) << coordinator.process().Log();
  EXPECT_EQ(coordinator.process().Log().find("lease expired"), std::string::npos) << coordinator.process().Log();
  coordinator.Start();  // same port, same data directory
  const auto status = Watch(coordinator.address(), job);
  EXPECT_EQ(status["state"], "SUCCEEDED") << status.dump();
  const auto objects = RunJson(LrodBinary() + " objects list --json --coordinator " + coordinator.address());
  EXPECT_EQ(Keys(objects["objects"]), Keys((*embedded_)["objects"]));
  // Every frame acknowledged before the kill is still stored: sending the stream again is a no-op.
  const auto again = Ingest(coordinator.address(), "kitchen");
  EXPECT_EQ(again["frames_duplicate"], ingested["frames_durable"]);
  EXPECT_EQ(again["frames_kept"], 0);
  a->Kill(SIGKILL);
  b->Kill(SIGKILL);
  fs::remove_all(dir);
}

#if LROD_FAULT_POINTS
// The coordinator process killed at a fault point (common/fault_point.h) with two workers busy,
// then restarted on the same data directory and port: the workers register again, what they
// held under the dead coordinator's leases is queued again or already stored, and the job ends
// with the embedded run's objects. An `ingest.` point kills it under `lrod ingest`, which is
// then sent again: what was stored before the kill is not stored twice.
class ClusterFaultTest : public ClusterTest, public ::testing::WithParamInterface<std::string> {};

// `lease.stored:2` -> `lease_stored_2`: a test name, a folder name.
std::string Identifier(std::string s) {
  std::replace_if(s.begin(), s.end(), [](char c) { return !std::isalnum(static_cast<unsigned char>(c)); }, '_');
  return s;
}

TEST_P(ClusterFaultTest, RestartedCoordinatorFinishesTheJob) {
  const std::string spec = GetParam();
  const std::string point = spec.substr(0, spec.find(':'));
  const fs::path dir = FreshDir("fault_" + Identifier(spec));
  Coordinator coordinator(dir / "data", testing::FreeLoopbackPort(), 5.0);
  coordinator.Start(spec);
  const bool in_ingest = point.rfind("ingest.", 0) == 0;
  uint64_t job = 0;
  std::unique_ptr<ChildProcess> a, b;
  if (in_ingest) {
    const auto cut = RunCommand(LrodBinary() + " ingest --json --coordinator " + coordinator.address() +
                                " --stream kitchen " + Quoted(kDataset));
    EXPECT_NE(cut.exit_code, 0) << "the ingest outlived its coordinator\n" << cut.out;
  } else {
    Ingest(coordinator.address(), "kitchen");
    a = StartWorker(coordinator.address(), dir / "a.log");
    b = StartWorker(coordinator.address(), dir / "b.log");
    job = Submit(coordinator.address(), "kitchen");
  }
  ASSERT_EQ(coordinator.process().Wait(120s), std::optional<int>(128 + SIGKILL)) << coordinator.process().Log();
  EXPECT_NE(coordinator.process().Log().find("lrod: fault point '" + point + "' reached"), std::string::npos)
      << coordinator.process().Log();
  coordinator.Start();
  if (in_ingest) {
    const auto again = Ingest(coordinator.address(), "kitchen");
    // The frames stored before the kill are no-ops now; the stream ends up whole.
    EXPECT_GT(again["frames_duplicate"].get<int>(), 0) << again.dump();
    EXPECT_LT(again["frames_duplicate"].get<int>(), 528) << again.dump();
    EXPECT_EQ(again["frames_durable"], 528) << again.dump();
    a = StartWorker(coordinator.address(), dir / "a.log");
    b = StartWorker(coordinator.address(), dir / "b.log");
    job = Submit(coordinator.address(), "kitchen");
  }
  const auto status = Watch(coordinator.address(), job);
  EXPECT_EQ(status["state"], "SUCCEEDED") << status.dump();
  const auto objects = RunJson(LrodBinary() + " objects list --json --coordinator " + coordinator.address());
  EXPECT_EQ(Keys(objects["objects"]), Keys((*embedded_)["objects"]));
  a->Kill(SIGKILL);
  b->Kill(SIGKILL);
  fs::remove_all(dir);
}

// The ingest's third commit; the coordinator's second lease, its worker not yet told; the first
// task's result, stored but not acknowledged (its worker's retry reaches a coordinator that
// no longer knows it); the objects built, not stored.
INSTANTIATE_TEST_SUITE_P(CoordinatorKilled, ClusterFaultTest,
                         ::testing::Values("ingest.stored:3", "lease.stored:2", "complete_task.stored",
                                           "global.before_write"),
                         [](const ::testing::TestParamInfo<std::string>& info) { return Identifier(info.param); });

// A worker killed holding a lease; the coordinator dies right after storing the expired lease
// as a failed attempt. Restarted, it leases the task again to another worker.
TEST_F(ClusterTest, CoordinatorKilledAfterStoringAnExpiredLease) {
  const fs::path dir = FreshDir("fault_expire");
  Coordinator coordinator(dir / "data", testing::FreeLoopbackPort(), 2.0);
  coordinator.Start("expire.stored");
  Ingest(coordinator.address(), "kitchen");
  auto victim = StartWorker(coordinator.address(), dir / "victim.log");
  const uint64_t job = Submit(coordinator.address(), "kitchen");
  ASSERT_TRUE(victim->WaitForLog("task [0-9]+ .*started", 60s).has_value()) << victim->Log();
  victim->Kill(SIGKILL);  // holding a lease
  ASSERT_EQ(coordinator.process().Wait(60s), std::optional<int>(128 + SIGKILL)) << coordinator.process().Log();
  EXPECT_NE(coordinator.process().Log().find("lease expired"), std::string::npos) << coordinator.process().Log();
  EXPECT_NE(coordinator.process().Log().find("lrod: fault point 'expire.stored' reached"), std::string::npos)
      << coordinator.process().Log();
  coordinator.Start();
  auto survivor = StartWorker(coordinator.address(), dir / "survivor.log");
  const auto status = Watch(coordinator.address(), job);
  EXPECT_EQ(status["state"], "SUCCEEDED") << status.dump();
  const auto objects = RunJson(LrodBinary() + " objects list --json --coordinator " + coordinator.address());
  EXPECT_EQ(Keys(objects["objects"]), Keys((*embedded_)["objects"]));
  survivor->Kill(SIGKILL);
  fs::remove_all(dir);
}
#endif  // LROD_FAULT_POINTS

// A worker whose lease expired cannot commit; a duplicate commit changes nothing. Driven by
// hand through the worker RPCs, against a real coordinator process.
TEST_F(ClusterTest, StaleLeaseCannotCommitAndDuplicateCommitChangesNothing) {
  const fs::path dir = FreshDir("stale");
  Coordinator coordinator(dir / "data", testing::FreeLoopbackPort(), 1.0);
  coordinator.Start();
  Ingest(coordinator.address(), "kitchen");
  const uint64_t job = Submit(coordinator.address(), "kitchen");
  auto stub = v1::Coordinator::NewStub(wire::MakeChannel(coordinator.address()));
  auto register_worker = [&] {
    grpc::ClientContext context;
    v1::RegisterWorkerReply reply;
    EXPECT_TRUE(stub->RegisterWorker(&context, {}, &reply).ok());
    v1::WorkerIdentity w;
    w.set_worker_id(reply.worker_id());
    w.set_incarnation(reply.incarnation());
    return w;
  };
  auto lease = [&](const v1::WorkerIdentity& w) {
    grpc::ClientContext context;
    v1::LeaseTaskRequest request;
    *request.mutable_worker() = w;
    v1::LeaseTaskReply reply;
    EXPECT_TRUE(stub->LeaseTask(&context, request, &reply).ok());
    return reply;
  };
  auto commit = [&](const v1::WorkerIdentity& w, const v1::TaskAssignment& t, v1::CompleteTaskReply* reply) {
    grpc::ClientContext context;
    v1::CompleteTaskRequest request;
    *request.mutable_worker() = w;
    request.mutable_lease()->set_task_id(t.task_id());
    request.mutable_lease()->set_epoch(t.epoch());
    request.mutable_result()->set_candidates(11);
    return stub->CompleteTask(&context, request, reply);
  };
  auto job_status = [&] {
    grpc::ClientContext context;
    v1::JobRequest request;
    request.set_job_id(job);
    v1::JobStatus status;
    EXPECT_TRUE(stub->GetJob(&context, request, &status).ok());
    return status;
  };
  const v1::WorkerIdentity slow = register_worker(), fast = register_worker();
  const v1::LeaseTaskReply first = lease(slow);
  ASSERT_TRUE(first.has_task());
  std::this_thread::sleep_for(1800ms);  // past the 1 s lease: the reaper queues it again
  v1::TaskAssignment second;
  for (int i = 0; i < 50 && second.task_id() != first.task().task_id(); ++i) {
    const v1::LeaseTaskReply r = lease(fast);
    if (r.has_task()) second = r.task();
  }
  ASSERT_EQ(second.task_id(), first.task().task_id());
  EXPECT_GT(second.epoch(), first.task().epoch());

  v1::CompleteTaskReply reply;
  const grpc::Status stale = commit(slow, first.task(), &reply);
  EXPECT_EQ(stale.error_code(), grpc::StatusCode::ABORTED) << stale.error_message();
  // The reaper may expire `fast` too while we were looping; keep its lease alive once.
  {
    grpc::ClientContext context;
    v1::HeartbeatRequest hb;
    *hb.mutable_worker() = fast;
    hb.add_leases()->set_task_id(second.task_id());
    hb.mutable_leases(0)->set_epoch(second.epoch());
    v1::HeartbeatReply hr;
    ASSERT_TRUE(stub->Heartbeat(&context, hb, &hr).ok());
    ASSERT_EQ(hr.renewed_size(), 1);
  }
  ASSERT_TRUE(commit(fast, second, &reply).ok());
  EXPECT_FALSE(reply.duplicate());
  const v1::JobStatus after_first = job_status();
  ASSERT_TRUE(commit(fast, second, &reply).ok());
  EXPECT_TRUE(reply.duplicate());
  const v1::JobStatus after_duplicate = job_status();
  EXPECT_EQ(after_duplicate.tasks_done(), after_first.tasks_done());
  EXPECT_EQ(after_duplicate.candidates(), after_first.candidates());
  EXPECT_EQ(after_first.candidates(), 11u);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace lrod
