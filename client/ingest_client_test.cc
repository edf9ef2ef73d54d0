// IngestDataset against an in-process fake coordinator that records what it is sent: the header,
// every frame in order, images exactly on the frames Θmotion keeps, the reply, and errors.

#include "client/ingest_client.h"

#include <mutex>

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "dataset/open_dataset.h"
#include "proto/grpc_util.h"

namespace lrod::client {
namespace {

constexpr char kSim[] = "sim:kitchen?minutes=0.1&seed=1";

class RecordingCoordinator final : public v1::Coordinator::Service {
 public:
  grpc::Status Ingest(grpc::ServerContext*, grpc::ServerReader<v1::IngestRequest>* reader,
                      v1::IngestReply* reply) override {
    std::lock_guard<std::mutex> lock(mutex_);
    v1::IngestRequest request;
    uint64_t frames = 0, with_images = 0;
    while (reader->Read(&request)) {
      messages_.push_back(request);
      if (!request.has_frame()) continue;
      ++frames;
      if (!request.frame().color().empty()) ++with_images;
      if (refuse_frame_.has_value() && request.frame().index() == *refuse_frame_) {
        return grpc::Status(grpc::StatusCode::INVALID_ARGUMENT,
                            request.frame().source() + ": refused by the test");
      }
    }
    if (!final_error_.ok()) return final_error_;
    reply->set_stream(messages_.empty() ? "" : messages_[0].header().stream());
    reply->set_frames_received(frames);
    reply->set_frames_durable(frames);
    reply->set_frames_kept(with_images);
    reply->set_sequences_total(1);
    return grpc::Status::OK;
  }

  std::vector<v1::IngestRequest> TakeMessages() {
    std::lock_guard<std::mutex> lock(mutex_);
    return std::exchange(messages_, {});
  }
  void RefuseFrame(uint64_t index) { refuse_frame_ = index; }
  void FailAtTheEnd(grpc::Status status) { final_error_ = std::move(status); }

 private:
  std::mutex mutex_;
  std::vector<v1::IngestRequest> messages_;
  std::optional<uint64_t> refuse_frame_;
  grpc::Status final_error_;
};

class IngestTest : public ::testing::Test {
 protected:
  void SetUp() override {
    grpc::ServerBuilder builder;
    wire::ConfigureServerBuilder(builder);
    builder.RegisterService(&service_);
    server_ = builder.BuildAndStart();
    ASSERT_NE(server_, nullptr);
    stub_ = v1::Coordinator::NewStub(server_->InProcessChannel(wire::DefaultChannelArguments()));
  }
  void TearDown() override { server_->Shutdown(); }

  RecordingCoordinator service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<v1::Coordinator::Stub> stub_;
};

std::unique_ptr<Dataset> Open(const std::string& uri) {
  auto dataset = OpenDataset(uri);
  EXPECT_TRUE(dataset.ok()) << dataset.status();
  return dataset.ok() ? std::move(*dataset) : nullptr;
}

// Θmotion over the dataset's poses, computed independently of the client: which frames it keeps.
std::vector<bool> KeptByMotionFilter(const std::string& uri,
                                     const discovery::MotionFilterOptions& motion) {
  std::unique_ptr<Dataset> dataset = Open(uri);
  dataset->set_image_filter([](const Frame&) { return false; });  // metadata is enough
  std::vector<double> timestamps;
  std::vector<Eigen::Isometry3d> poses;
  for (;;) {
    auto next = dataset->Next();
    EXPECT_TRUE(next.ok()) << next.status();
    if (!next.ok() || !next->has_value()) break;
    EXPECT_TRUE((*next)->pose.has_value());
    timestamps.push_back((*next)->timestamp);
    poses.push_back(*(*next)->pose);
  }
  auto decisions = discovery::SequenceTrajectory(timestamps, poses, motion);
  EXPECT_TRUE(decisions.ok()) << decisions.status();
  std::vector<bool> kept;
  for (const auto& d : *decisions) kept.push_back(d.kept);
  return kept;
}

IngestClientOptions Options() {
  IngestClientOptions options;
  options.stream = "kitchen";
  options.motion.gamma_min = 0.1;  // not the default, so the header must carry it
  options.motion.max_sequence_length = 20;
  return options;
}

TEST_F(IngestTest, HeaderThenEveryFrameInOrderWithImagesExactlyOnKeptFrames) {
  const IngestClientOptions options = Options();
  std::unique_ptr<Dataset> dataset = Open(kSim);
  std::vector<IngestProgress> progress;
  auto reply = IngestDataset(*stub_, *dataset, options,
                             [&](const IngestProgress& p) { progress.push_back(p); });
  ASSERT_TRUE(reply.ok()) << reply.status();
  const std::vector<v1::IngestRequest> messages = service_.TakeMessages();

  ASSERT_FALSE(messages.empty());
  ASSERT_TRUE(messages[0].has_header());
  EXPECT_EQ(messages[0].header().stream(), "kitchen");
  EXPECT_EQ(nlohmann::json::parse(messages[0].header().motion_options_json()),
            nlohmann::json(options.motion));
  EXPECT_EQ(messages[0].header().intrinsics().width(), dataset->intrinsics().width);
  EXPECT_EQ(messages[0].header().intrinsics().fx(), dataset->intrinsics().fx);
  EXPECT_EQ(messages[0].header().dataset(), dataset->description());

  const std::vector<bool> kept = KeptByMotionFilter(kSim, options.motion);
  ASSERT_EQ(messages.size(), kept.size() + 1);
  EXPECT_EQ(kept.size(), 132u);  // 0.1 min at 22 fps
  size_t with_images = 0;
  for (size_t i = 0; i < kept.size(); ++i) {
    const v1::IngestRequest& m = messages[i + 1];
    ASSERT_TRUE(m.has_frame()) << i;
    EXPECT_EQ(m.frame().index(), i);
    EXPECT_EQ(m.frame().pose().rows_size(), 12) << i;
    EXPECT_EQ(!m.frame().color().empty(), kept[i]) << "frame " << i;
    EXPECT_EQ(!m.frame().depth().empty(), kept[i]) << "frame " << i;
    with_images += kept[i];
  }
  EXPECT_GT(with_images, 5u);
  EXPECT_LT(with_images, kept.size() / 2);

  EXPECT_EQ(reply->stream(), "kitchen");
  EXPECT_EQ(reply->frames_received(), kept.size());
  EXPECT_EQ(reply->frames_kept(), with_images);
  ASSERT_EQ(progress.size(), kept.size());
  EXPECT_EQ(progress.back().frames_sent, kept.size());
  EXPECT_EQ(progress.back().frames_read, kept.size());
  EXPECT_EQ(progress.back().frames_with_images, with_images);
  EXPECT_EQ(progress.back().frames_total, dataset->size_hint());
}

TEST_F(IngestTest, SameMessagesWhateverTheNumberOfEncodeThreads) {
  IngestClientOptions options = Options();
  std::vector<std::string> runs;
  for (int threads : {1, 3}) {
    options.encode_threads = threads;
    options.max_frames_in_flight = threads == 1 ? 1 : 0;
    std::unique_ptr<Dataset> dataset = Open(kSim);
    ASSERT_TRUE(IngestDataset(*stub_, *dataset, options).ok());
    std::string bytes;
    for (const auto& m : service_.TakeMessages()) bytes += m.SerializeAsString();
    runs.push_back(bytes);
  }
  EXPECT_EQ(runs[0], runs[1]);
}

TEST_F(IngestTest, WithoutPrefilterEveryFrameCarriesImages) {
  IngestClientOptions options = Options();
  options.prefilter = false;
  std::unique_ptr<Dataset> dataset = Open("sim:kitchen?minutes=0.02&seed=1");
  ASSERT_TRUE(IngestDataset(*stub_, *dataset, options).ok());
  auto messages = service_.TakeMessages();
  ASSERT_GT(messages.size(), 20u);
  for (size_t i = 1; i < messages.size(); ++i) EXPECT_FALSE(messages[i].frame().color().empty()) << i;
}

TEST_F(IngestTest, TheServersRefusalIsReturnedWithItsMessage) {
  service_.RefuseFrame(20);
  std::unique_ptr<Dataset> dataset = Open(kSim);
  const auto reply = IngestDataset(*stub_, *dataset, Options());
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.status().code(), absl::StatusCode::kInvalidArgument);
  const auto messages = service_.TakeMessages();
  ASSERT_EQ(messages.size(), 22u);  // the header and frames 0..20
  EXPECT_EQ(std::string(reply.status().message()),
            messages.back().frame().source() + ": refused by the test");
  EXPECT_NE(messages.back().frame().source().find("20"), std::string::npos)
      << messages.back().frame().source();
}

TEST_F(IngestTest, AnErrorInTheFinalReplyIsReturned) {
  service_.FailAtTheEnd(grpc::Status(grpc::StatusCode::FAILED_PRECONDITION,
                                     "stream kitchen was ingested with other motion options"));
  std::unique_ptr<Dataset> dataset = Open("sim:kitchen?minutes=0.02&seed=1");
  const auto reply = IngestDataset(*stub_, *dataset, Options());
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(std::string(reply.status().message()),
            "stream kitchen was ingested with other motion options");
}

// A reader that never asks the image filter (it decodes every frame): 4 x 4 images, the camera
// moving 5 cm along x per frame, frames without a pose from `pose_until` on, and a read error at
// `error_at`.
class FakeDataset final : public Dataset {
 public:
  FakeDataset(size_t frames, size_t pose_until, std::optional<size_t> error_at)
      : frames_(frames), pose_until_(pose_until), error_at_(error_at) {
    intrinsics_ = CameraIntrinsics::KinectAt(4, 4);
  }
  const CameraIntrinsics& intrinsics() const override { return intrinsics_; }
  std::string description() const override { return "fake dataset"; }
  std::optional<size_t> size_hint() const override { return frames_; }
  absl::StatusOr<std::optional<Frame>> Next() override {
    if (next_ == frames_) return std::optional<Frame>();
    const size_t i = next_++;
    if (error_at_ == i) {
      return absl::DataLossError("fake/depth_" + std::to_string(i) + ".png (frame " +
                                 std::to_string(i) + "): truncated PNG");
    }
    Frame f;
    f.index = i;
    f.timestamp = 0.05 * static_cast<double>(i);
    f.source = "fake/rgb_" + std::to_string(i) + ".png";
    f.color = cv::Mat(4, 4, CV_8UC3, cv::Scalar(10, 20, 30));
    f.depth = cv::Mat(4, 4, CV_32FC1, cv::Scalar(1.5f));
    if (i < pose_until_) {
      Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
      pose.translation().x() = 0.05 * static_cast<double>(i);
      f.pose = pose;
    }
    return std::optional<Frame>(std::move(f));
  }

 private:
  CameraIntrinsics intrinsics_;
  size_t frames_, pose_until_;
  std::optional<size_t> error_at_;
  size_t next_ = 0;
};

IngestClientOptions DefaultMotion() {
  IngestClientOptions options;
  options.stream = "fake";
  return options;
}

TEST_F(IngestTest, AReaderThatDecodesEverythingStillSendsOnlyKeptImages) {
  // 5 cm per frame, gamma_min 0.08: kept every second frame (10 cm > 8 cm, 5 cm is not).
  FakeDataset dataset(10, 10, std::nullopt);
  ASSERT_TRUE(IngestDataset(*stub_, dataset, DefaultMotion()).ok());
  const auto messages = service_.TakeMessages();
  ASSERT_EQ(messages.size(), 11u);
  for (size_t i = 0; i < 10; ++i) {
    EXPECT_EQ(!messages[i + 1].frame().color().empty(), i % 2 == 0) << i;
    EXPECT_EQ(messages[i + 1].frame().source(), "fake/rgb_" + std::to_string(i) + ".png");
  }
}

TEST_F(IngestTest, FramesWithoutPosesCarryImagesForTheCoordinatorsOdometry) {
  FakeDataset dataset(6, 0, std::nullopt);
  ASSERT_TRUE(IngestDataset(*stub_, dataset, DefaultMotion()).ok());
  const auto messages = service_.TakeMessages();
  ASSERT_EQ(messages.size(), 7u);
  for (size_t i = 1; i < messages.size(); ++i) {
    EXPECT_FALSE(messages[i].frame().color().empty()) << i;
    EXPECT_EQ(messages[i].frame().pose().rows_size(), 0) << i;
  }
}

TEST_F(IngestTest, OnceAFrameHasNoPoseEveryLaterFrameCarriesImages) {
  FakeDataset dataset(8, 3, std::nullopt);  // poses on frames 0, 1, 2
  ASSERT_TRUE(IngestDataset(*stub_, dataset, DefaultMotion()).ok());
  const auto messages = service_.TakeMessages();
  ASSERT_EQ(messages.size(), 9u);
  const std::vector<bool> expected = {true, false, true, true, true, true, true, true};
  for (size_t i = 0; i < 8; ++i) EXPECT_EQ(!messages[i + 1].frame().color().empty(), expected[i]) << i;
}

TEST_F(IngestTest, ADatasetErrorNamesTheFrameAndWhatCameBeforeIsCommitted) {
  FakeDataset dataset(10, 10, 6);
  const auto reply = IngestDataset(*stub_, dataset, DefaultMotion());
  ASSERT_FALSE(reply.ok());
  EXPECT_EQ(reply.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(std::string(reply.status().message()), "fake/depth_6.png (frame 6): truncated PNG");
  // Frames 0..5 went out, then the marker that the stream broke off (not finished).
  const auto messages = service_.TakeMessages();
  ASSERT_EQ(messages.size(), 8u);
  EXPECT_EQ(messages[6].frame().index(), 5u);
  EXPECT_EQ(messages.back().item_case(), v1::IngestRequest::kAbandon);
}

TEST(IngestClientOptions, ValidateNamesTheField) {
  IngestClientOptions options;
  EXPECT_EQ(std::string(options.Validate().message()),
            "stream must be 1 to 64 characters of A-Z a-z 0-9 _ . -, got ''");
  options.stream = "robot-1.day_2";
  EXPECT_TRUE(options.Validate().ok());
  options.stream = "has space";
  EXPECT_FALSE(options.Validate().ok());
  options.stream = std::string(65, 'a');
  EXPECT_FALSE(options.Validate().ok());
  options.stream = std::string(64, 'a');
  EXPECT_TRUE(options.Validate().ok());
  options.encode_threads = 0;
  EXPECT_EQ(std::string(options.Validate().message()), "encode_threads must be 1 to 256, got 0");
  options.encode_threads = 2;
  options.max_frames_in_flight = -1;
  EXPECT_EQ(std::string(options.Validate().message()), "max_frames_in_flight must be >= 0, got -1");
  options.max_frames_in_flight = 0;
  options.motion.gamma_max = 0.01;  // below gamma_min
  EXPECT_EQ(std::string(options.Validate().message()).rfind("motion: ", 0), 0u);
}

}  // namespace
}  // namespace lrod::client
