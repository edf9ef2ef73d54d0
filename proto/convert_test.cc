#include "proto/convert.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_cat.h"
#include "dataset/reader_test_util.h"

namespace lrod::wire {
namespace {

using ::testing::HasSubstr;
using testing_util::TempDir;
using testing_util::WriteImage;
using testing_util::WriteText;

constexpr float kNanF = std::numeric_limits<float>::quiet_NaN();

// ---- bit-exact comparison of every field ----------------------------------------------------

template <typename T>
void ExpectSameBytes(const std::vector<T>& a, const std::vector<T>& b, const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  if (!a.empty()) {
    EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(T)), 0) << what;
  }
}

void ExpectSameBits(float a, float b, const char* what) {
  EXPECT_EQ(std::bit_cast<uint32_t>(a), std::bit_cast<uint32_t>(b)) << what;
}

void ExpectSameVector(const Eigen::Vector3f& a, const Eigen::Vector3f& b, const char* what) {
  EXPECT_EQ(std::memcmp(a.data(), b.data(), sizeof(float) * 3), 0) << what;
}

void ExpectSamePose(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  EXPECT_EQ(std::memcmp(a.matrix().data(), b.matrix().data(), sizeof(double) * 16), 0)
      << a.matrix() << "\nvs\n" << b.matrix();
}

void ExpectSameFpfh(const discovery::FpfhSet& a, const discovery::FpfhSet& b) {
  ExpectSameBits(a.voxel_size, b.voxel_size, "fpfh voxel_size");
  ExpectSameBytes(a.centres, b.centres, "fpfh centres");
  ExpectSameBytes(a.descriptors, b.descriptors, "fpfh descriptors");
}

void ExpectSameCandidate(const discovery::Candidate& a, const discovery::Candidate& b) {
  EXPECT_EQ(a.id, b.id);
  EXPECT_EQ(a.frame_id, b.frame_id);
  EXPECT_EQ(a.sequence_id, b.sequence_id);
  EXPECT_EQ(std::bit_cast<uint64_t>(a.timestamp), std::bit_cast<uint64_t>(b.timestamp));
  EXPECT_EQ(a.frame_kept, b.frame_kept);
  EXPECT_EQ(a.image_width, b.image_width);
  EXPECT_EQ(a.image_height, b.image_height);
  EXPECT_EQ(a.pixels, b.pixels);
  ExpectSameBytes(a.points_camera, b.points_camera, "points_camera");
  ExpectSameBytes(a.points_world, b.points_world, "points_world");
  ExpectSameBytes(a.colors, b.colors, "colors");
  ExpectSamePose(a.pose, b.pose);
  ASSERT_EQ(a.support_planes.size(), b.support_planes.size());
  for (size_t i = 0; i < a.support_planes.size(); ++i) {
    ExpectSameVector(a.support_planes[i].normal, b.support_planes[i].normal, "plane normal");
    ExpectSameBits(a.support_planes[i].d, b.support_planes[i].d, "plane d");
    EXPECT_EQ(a.support_planes[i].vertical, b.support_planes[i].vertical);
    EXPECT_EQ(a.support_planes[i].inliers, b.support_planes[i].inliers);
  }
  ExpectSameBits(a.objectness, b.objectness, "objectness");
  const discovery::CandidateFeatures& fa = a.features;
  const discovery::CandidateFeatures& fb = b.features;
  ExpectSameBytes(fa.lab_histogram_6, fb.lab_histogram_6, "lab_histogram_6");
  ExpectSameBytes(fa.lab_histogram_10, fb.lab_histogram_10, "lab_histogram_10");
  ExpectSameFpfh(fa.fpfh_1cm, fb.fpfh_1cm);
  ExpectSameFpfh(fa.fpfh_3mm, fb.fpfh_3mm);
  ExpectSameVector(fa.extent, fb.extent, "extent");
  ExpectSameBits(fa.shape.linearity, fb.shape.linearity, "linearity");
  ExpectSameBits(fa.shape.planarity, fb.shape.planarity, "planarity");
  ExpectSameBits(fa.shape.scatterness, fb.shape.scatterness, "scatterness");
  ExpectSameVector(fa.eigenvalues, fb.eigenvalues, "eigenvalues");
  ExpectSameVector(fa.centroid_world, fb.centroid_world, "centroid_world");
  EXPECT_EQ(fa.num_points, fb.num_points);
  EXPECT_EQ(fa.geometry_computed, fb.geometry_computed);
  ExpectSameBits(fa.occupancy.voxel_size, fb.occupancy.voxel_size, "occupancy voxel_size");
  EXPECT_EQ(fa.occupancy.keys, fb.occupancy.keys);
  ExpectSameVector(fa.bounds_lo, fb.bounds_lo, "bounds_lo");
  ExpectSameVector(fa.bounds_hi, fb.bounds_hi, "bounds_hi");
  EXPECT_EQ(fa.mean_lab_computed, fb.mean_lab_computed);
  ExpectSameVector(fa.mean_lab, fb.mean_lab, "mean_lab");
  ExpectSameBits(fa.trimmed_box_fraction, fb.trimmed_box_fraction, "trimmed_box_fraction");
  EXPECT_EQ(fa.trimmed_box_valid, fb.trimmed_box_valid);
  ExpectSameVector(fa.trimmed_lo, fb.trimmed_lo, "trimmed_lo");
  ExpectSameVector(fa.trimmed_hi, fb.trimmed_hi, "trimmed_hi");
}

// ---- random data ------------------------------------------------------------------------------

class Random {
 public:
  explicit Random(uint64_t seed) : rng_(seed) {}
  float F(float lo = -10.0f, float hi = 10.0f) {
    return std::uniform_real_distribution<float>(lo, hi)(rng_);
  }
  double D(double lo = -1e3, double hi = 1e3) {
    return std::uniform_real_distribution<double>(lo, hi)(rng_);
  }
  uint64_t U64() { return rng_(); }
  uint32_t Below(uint32_t n) { return static_cast<uint32_t>(rng_() % n); }
  Eigen::Vector3f V() { return Eigen::Vector3f(F(), F(), F()); }
  std::vector<Eigen::Vector3f> Points(size_t n) {
    std::vector<Eigen::Vector3f> out(n);
    for (auto& p : out) p = V();
    // Values that a careless text or double conversion would change.
    if (n > 2) {
      out[0] = Eigen::Vector3f(-0.0f, std::numeric_limits<float>::denorm_min(), 1e-38f);
      out[1] = Eigen::Vector3f(std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                               0.1f);
    }
    return out;
  }
  std::vector<std::array<uint8_t, 3>> Colors(size_t n) {
    std::vector<std::array<uint8_t, 3>> out(n);
    for (auto& c : out) c = {uint8_t(Below(256)), uint8_t(Below(256)), uint8_t(Below(256))};
    return out;
  }
  std::vector<float> Floats(size_t n) {
    std::vector<float> out(n);
    for (float& f : out) f = F(0.0f, 1.0f);
    return out;
  }
  Eigen::Isometry3d Pose() {
    Eigen::Quaterniond q(D(-1, 1), D(-1, 1), D(-1, 1), D(-1, 1));
    q.normalize();
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = q.toRotationMatrix();
    pose.translation() = Eigen::Vector3d(D(), D(), D());
    return pose;
  }
  discovery::FpfhSet Fpfh(size_t n) {
    discovery::FpfhSet set;
    set.voxel_size = F(0.001f, 0.02f);
    set.centres = Points(n);
    set.descriptors.resize(n);
    for (auto& d : set.descriptors) {
      for (float& bin : d) bin = F(0.0f, 100.0f);
    }
    return set;
  }

  discovery::Candidate Candidate(uint64_t id) {
    discovery::Candidate c;
    c.id = id;
    c.frame_id = U64();
    c.sequence_id = U64();
    c.timestamp = D(0, 1e9);
    c.frame_kept = Below(2) == 1;
    c.image_width = 64;
    c.image_height = 48;
    for (uint32_t p = 0; p < 64 * 48; ++p) {
      if (Below(10) == 0) c.pixels.push_back(p);
    }
    c.points_camera = Points(c.pixels.size());
    c.points_world = Points(c.pixels.size());
    c.colors = Colors(c.pixels.size());
    c.pose = Pose();
    for (int i = 0; i < 2; ++i) {
      discovery::SupportPlane plane;
      plane.normal = V().normalized();
      plane.d = F();
      plane.vertical = i == 1;
      plane.inliers = Below(100000);
      c.support_planes.push_back(plane);
    }
    c.objectness = F(0, 1);
    discovery::CandidateFeatures& f = c.features;
    f.lab_histogram_6 = Floats(216);
    f.lab_histogram_10 = Floats(1000);
    f.fpfh_1cm = Fpfh(17);
    f.fpfh_3mm = Fpfh(5);
    // PCL writes NaN bins for points without neighbours: they travel bit for bit.
    f.fpfh_1cm.descriptors[3][7] = kNanF;
    f.lab_histogram_6[5] = -kNanF;
    f.extent = V();
    f.shape = {F(0, 1), F(0, 1), F(0, 1)};
    f.eigenvalues = V();
    f.centroid_world = V();
    f.num_points = Below(1 << 20);
    f.geometry_computed = true;
    f.bounds_lo = V();
    f.bounds_hi = V();
    f.mean_lab_computed = true;
    f.mean_lab = Eigen::Vector3f(F(0, 255), F(0, 255), F(0, 255));
    f.trimmed_box_fraction = F(0, 0.2f);
    f.trimmed_box_valid = Below(2) == 1;
    f.trimmed_lo = V();
    f.trimmed_hi = V();
    f.occupancy.voxel_size = 0.02f;
    uint64_t key = 0;
    for (int i = 0; i < 40; ++i) f.occupancy.keys.push_back(key += 1 + Below(1000));
    return c;
  }

 private:
  std::mt19937_64 rng_;
};

// Through the proto, its bytes on the wire, and back.
template <typename Message, typename T>
Message ThroughTheWire(const T& value) {
  Message message;
  ToProto(value, &message);
  Message parsed;
  EXPECT_TRUE(parsed.ParseFromString(message.SerializeAsString()));
  return parsed;
}

void ExpectInvalid(const absl::Status& status, const std::vector<std::string>& substrings) {
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
  for (const std::string& s : substrings) {
    EXPECT_THAT(std::string(status.message()), HasSubstr(s));
  }
}

// ---- poses and intrinsics -------------------------------------------------------------------

TEST(PoseConversion, RoundTripsBitForBit) {
  Random random(1);
  for (int i = 0; i < 50; ++i) {
    const Eigen::Isometry3d pose = random.Pose();
    const v1::Pose message = ThroughTheWire<v1::Pose>(pose);
    ASSERT_EQ(message.rows_size(), 12);
    EXPECT_EQ(message.rows(3), pose.translation().x());  // row-major 3x4
    EXPECT_EQ(message.rows(4), pose.matrix()(1, 0));
    absl::StatusOr<Eigen::Isometry3d> back = FromProto(message);
    ASSERT_TRUE(back.ok()) << back.status();
    ExpectSamePose(*back, pose);
  }
}

TEST(PoseConversion, ElevenNumbersOrNanAreInvalid) {
  v1::Pose pose;
  ToProto(Eigen::Isometry3d::Identity(), &pose);
  pose.mutable_rows()->RemoveLast();
  ExpectInvalid(FromProto(pose).status(), {"Pose.rows", "11", "expected 12"});
  ToProto(Eigen::Isometry3d::Identity(), &pose);
  pose.set_rows(7, std::nan(""));
  ExpectInvalid(FromProto(pose).status(), {"Pose.rows", "[7]", "not finite"});
  pose.set_rows(7, std::numeric_limits<double>::infinity());
  ExpectInvalid(FromProto(pose).status(), {"[7]", "not finite"});
}

TEST(IntrinsicsConversion, RoundTripsAndChecksValues) {
  CameraIntrinsics k;
  k.fx = 517.3;
  k.fy = 516.5;
  k.cx = 318.6;
  k.cy = 255.3;
  k.width = 640;
  k.height = 480;
  k.depth_scale = 1000.0;
  absl::StatusOr<CameraIntrinsics> back = FromProto(ThroughTheWire<v1::CameraIntrinsics>(k));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->fx, k.fx);
  EXPECT_EQ(back->fy, k.fy);
  EXPECT_EQ(back->cx, k.cx);
  EXPECT_EQ(back->cy, k.cy);
  EXPECT_EQ(back->width, k.width);
  EXPECT_EQ(back->height, k.height);
  EXPECT_EQ(back->depth_scale, 1000.0);

  v1::CameraIntrinsics message;
  ToProto(k, &message);
  message.clear_depth_scale();  // not given: the default
  EXPECT_EQ(FromProto(message)->depth_scale, CameraIntrinsics{}.depth_scale);
  message.set_fy(0);
  ExpectInvalid(FromProto(message).status(), {"CameraIntrinsics.fy", "> 0"});
  ToProto(k, &message);
  message.set_height(0);
  ExpectInvalid(FromProto(message).status(), {"CameraIntrinsics.height"});
  ToProto(k, &message);
  message.set_cx(std::nan(""));
  ExpectInvalid(FromProto(message).status(), {"CameraIntrinsics.cx", "not finite"});
  ToProto(k, &message);
  message.set_depth_scale(-5);
  ExpectInvalid(FromProto(message).status(), {"CameraIntrinsics.depth_scale"});
}

// ---- frames -----------------------------------------------------------------------------------

TEST(FrameEncodeOptions, ValidateNamesTheField) {
  FrameEncodeOptions options;
  EXPECT_TRUE(options.Validate().ok());
  options.depth_scale = 0;
  ExpectInvalid(options.Validate(), {"FrameEncodeOptions.depth_scale"});
  options = {};
  options.png_compression = 10;
  ExpectInvalid(options.Validate(), {"FrameEncodeOptions.png_compression"});
  Frame frame;
  ExpectInvalid(EncodeFrame(frame, options).status(), {"png_compression"});
}

// A TUM folder of one frame whose raw depth covers every kind of value (no reading, the
// extremes, random), read by the TUM reader, survives encode + decode bit for bit.
void ExpectTumFrameSurvives(double depth_scale, uint64_t seed, v1::ImageEncoding encoding) {
  constexpr int kW = 40, kH = 30;
  TempDir dir;
  cv::Mat raw(kH, kW, CV_16UC1);
  cv::Mat color(kH, kW, CV_8UC3);
  std::mt19937 rng(seed);
  for (int r = 0; r < kH; ++r) {
    for (int c = 0; c < kW; ++c) {
      raw.at<uint16_t>(r, c) = static_cast<uint16_t>(rng() % 20000);  // a plausible room
      color.at<cv::Vec3b>(r, c) = cv::Vec3b(rng() % 256, rng() % 256, rng() % 256);
    }
  }
  raw.at<uint16_t>(0, 0) = 0;
  raw.at<uint16_t>(0, 1) = 1;
  raw.at<uint16_t>(0, 2) = 65534;
  raw.at<uint16_t>(0, 3) = 65535;  // saturated: the reader's "no reading"
  WriteImage(dir.path() / "rgb" / "1.png", color);
  WriteImage(dir.path() / "depth" / "1.png", raw);
  WriteText(dir.path() / "rgb.txt", "1.0 rgb/1.png\n");
  WriteText(dir.path() / "depth.txt", "1.0 depth/1.png\n");
  WriteText(dir.path() / "groundtruth.txt", "1.0 0.5 -1.25 2.0 0.1 0.2 0.3 0.9\n");
  WriteText(dir.path() / "camera.json",
            absl::StrCat(R"({"fx": 50.5, "fy": 50.25, "cx": 19.5, "cy": 14.5, "width": 40, )",
                         R"("height": 30, "depth_scale": )", depth_scale, "}"));
  std::unique_ptr<Dataset> dataset = testing_util::OpenOk(dir.path());
  ASSERT_NE(dataset, nullptr);
  const CameraIntrinsics intrinsics = dataset->intrinsics();
  ASSERT_EQ(intrinsics.depth_scale, depth_scale);
  absl::StatusOr<std::optional<Frame>> read = dataset->Next();
  ASSERT_TRUE(read.ok() && read->has_value()) << read.status();
  const Frame& frame = **read;
  ASSERT_TRUE(frame.pose.has_value());

  FrameEncodeOptions options;
  options.depth_scale = intrinsics.depth_scale;
  options.encoding = encoding;
  absl::StatusOr<v1::FrameData> data = EncodeFrame(frame, options);
  ASSERT_TRUE(data.ok()) << data.status();
  v1::FrameData parsed;
  ASSERT_TRUE(parsed.ParseFromString(data->SerializeAsString()));
  EXPECT_EQ(parsed.depth_scale(), depth_scale);
  absl::StatusOr<Frame> back = DecodeFrame(parsed, intrinsics);
  ASSERT_TRUE(back.ok()) << back.status();

  EXPECT_EQ(back->index, frame.index);
  EXPECT_EQ(back->timestamp, frame.timestamp);
  EXPECT_EQ(back->source, frame.source);
  ExpectSamePose(*back->pose, *frame.pose);
  ASSERT_EQ(back->color.type(), CV_8UC3);
  ASSERT_EQ(back->depth.type(), CV_32FC1);
  ASSERT_EQ(back->color.size(), frame.color.size());
  ASSERT_EQ(back->depth.size(), frame.depth.size());
  EXPECT_EQ(std::memcmp(back->color.data, frame.color.data, kW * kH * 3), 0);
  EXPECT_EQ(std::memcmp(back->depth.data, frame.depth.data, kW * kH * sizeof(float)), 0);
  EXPECT_EQ(back->depth.at<float>(0, 3), 0.0f);
  EXPECT_EQ(back->depth.at<float>(0, 1), static_cast<float>(1.0 / depth_scale));

  // And the stored image holds the file's raw values (65535 stored as 0, both "no reading").
  EXPECT_EQ(parsed.encoding(), encoding);
  cv::Mat stored;
  if (encoding == v1::IMAGE_ENCODING_PNG) {
    stored = cv::imdecode(cv::Mat(1, static_cast<int>(parsed.depth().size()), CV_8UC1,
                                  const_cast<char*>(parsed.depth().data())),
                          cv::IMREAD_UNCHANGED);
  } else {
    ASSERT_EQ(parsed.depth().size(), size_t{kW} * kH * 2);
    stored = cv::Mat(kH, kW, CV_16UC1);
    for (int i = 0; i < kW * kH; ++i) {  // little-endian
      const auto* b = reinterpret_cast<const uint8_t*>(parsed.depth().data()) + 2 * i;
      stored.at<uint16_t>(i / kW, i % kW) = static_cast<uint16_t>(b[0] | (b[1] << 8));
    }
    ASSERT_EQ(parsed.color().size(), size_t{kW} * kH * 3);
    EXPECT_EQ(std::memcmp(parsed.color().data(), frame.color.data, kW * kH * 3), 0);
  }
  ASSERT_EQ(stored.type(), CV_16UC1);
  cv::Mat expected = raw.clone();
  expected.setTo(0, raw == 65535);
  EXPECT_EQ(cv::countNonZero(stored != expected), 0);
}

TEST(FrameConversion, TumFrameSurvivesAt5000PerMetre) {
  ExpectTumFrameSurvives(5000.0, 3, v1::IMAGE_ENCODING_RAW);
  ExpectTumFrameSurvives(5000.0, 3, v1::IMAGE_ENCODING_PNG);
}
TEST(FrameConversion, TumFrameSurvivesAt1000PerMetre) {
  ExpectTumFrameSurvives(1000.0, 4, v1::IMAGE_ENCODING_RAW);
  ExpectTumFrameSurvives(1000.0, 4, v1::IMAGE_ENCODING_PNG);
}

Frame SmallFrame(const std::vector<float>& depths) {
  Frame frame;
  frame.index = 12;
  frame.timestamp = 3.25;
  frame.source = "rgb/3.25.png";
  frame.color = cv::Mat(1, static_cast<int>(depths.size()), CV_8UC3, cv::Scalar(1, 2, 3));
  frame.depth = cv::Mat(1, static_cast<int>(depths.size()), CV_32FC1);
  for (size_t i = 0; i < depths.size(); ++i) frame.depth.at<float>(0, int(i)) = depths[i];
  return frame;
}

CameraIntrinsics CameraOf(const Frame& frame) {
  CameraIntrinsics k;
  k.width = frame.depth.cols;
  k.height = frame.depth.rows;
  return k;
}

TEST(FrameConversion, RawIsTheDefaultAndFramesWithoutAnEncodingArePng) {
  const Frame frame = SmallFrame({1.0f, 2.0f, 3.0f});
  const v1::FrameData raw = *EncodeFrame(frame, FrameEncodeOptions{});
  EXPECT_EQ(raw.encoding(), v1::IMAGE_ENCODING_RAW);
  EXPECT_EQ(raw.color(), std::string("\x01\x02\x03\x01\x02\x03\x01\x02\x03", 9));
  // 5000, 10000, 15000 units, low byte first.
  EXPECT_EQ(raw.depth(), std::string("\x88\x13\x10\x27\x98\x3a", 6));
  // A frame stored before the encoding was recorded: PNG bytes, encoding unset.
  FrameEncodeOptions png;
  png.encoding = v1::IMAGE_ENCODING_PNG;
  v1::FrameData legacy = *EncodeFrame(frame, png);
  legacy.clear_encoding();
  absl::StatusOr<Frame> from_legacy = DecodeFrame(legacy, CameraOf(frame));
  absl::StatusOr<Frame> from_raw = DecodeFrame(raw, CameraOf(frame));
  ASSERT_TRUE(from_legacy.ok()) << from_legacy.status();
  ASSERT_TRUE(from_raw.ok()) << from_raw.status();
  EXPECT_EQ(cv::countNonZero(from_legacy->depth != from_raw->depth), 0);
  EXPECT_EQ(cv::norm(from_legacy->color, from_raw->color, cv::NORM_INF), 0.0);
}

TEST(FrameConversion, DepthRoundsToRawUnitsAndDropsWhatDoesNotFit) {
  const float nan = kNanF, inf = std::numeric_limits<float>::infinity();
  // 5000 per metre: 1 m = 5000; 0.10003 m rounds to 500 (0.1 m); 13.1068 m = 65534 fits;
  // 13.107 m = 65535 and 20 m do not; negatives, NaN and infinity are no reading.
  const Frame frame = SmallFrame({1.0f, 0.10003f, 13.1068f, 13.107f, 20.0f, -1.0f, nan, inf, 0.0f});
  absl::StatusOr<v1::FrameData> data = EncodeFrame(frame, FrameEncodeOptions{});
  ASSERT_TRUE(data.ok()) << data.status();
  absl::StatusOr<Frame> back = DecodeFrame(*data, CameraOf(frame));
  ASSERT_TRUE(back.ok()) << back.status();
  const float unit = static_cast<float>(1.0 / 5000.0);
  const std::vector<float> expected = {5000 * unit, 500 * unit, 65534 * unit, 0, 0, 0, 0, 0, 0};
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(back->depth.at<float>(0, int(i)), expected[i]) << "pixel " << i;
  }
  EXPECT_FALSE(back->pose.has_value());  // the frame had none
}

TEST(FrameConversion, DepthRoundsHalvesUpInBothEncodingsAsStdRoundDoes) {
  // At 4 units per metre these depths are exact halves of a unit, and 16383.625 m is 65534.5
  // units, which rounds to 65535: no reading.
  std::vector<float> depths = {0.125f, 0.375f, 0.625f, 1.875f, 16383.5f, 16383.625f};
  const std::vector<float> expected_units = {1, 2, 3, 8, 65534, 0};
  // And random depths against std::round itself.
  std::mt19937 random(7);
  std::uniform_real_distribution<float> metres(0.0f, 20000.0f);
  for (int i = 0; i < 200; ++i) depths.push_back(metres(random));
  const Frame frame = SmallFrame(depths);
  for (const v1::ImageEncoding encoding : {v1::IMAGE_ENCODING_RAW, v1::IMAGE_ENCODING_PNG}) {
    FrameEncodeOptions options;
    options.depth_scale = 4.0;
    options.encoding = encoding;
    absl::StatusOr<v1::FrameData> data = EncodeFrame(frame, options);
    ASSERT_TRUE(data.ok()) << data.status();
    absl::StatusOr<Frame> back = DecodeFrame(*data, CameraOf(frame));
    ASSERT_TRUE(back.ok()) << back.status();
    for (size_t i = 0; i < depths.size(); ++i) {
      double units = std::round(static_cast<double>(depths[i]) * 4.0);
      if (i < expected_units.size()) {
        EXPECT_EQ(units >= 65535.0 ? 0.0 : units, expected_units[i]);
      }
      if (units >= 65535.0) units = 0.0;
      EXPECT_EQ(back->depth.at<float>(0, static_cast<int>(i)), static_cast<float>(units) * 0.25f)
          << "pixel " << i << " (" << depths[i] << " m), encoding " << encoding;
    }
  }
}

TEST(FrameConversion, WithoutImagesCarriesOnlyTheMetadata) {
  Frame frame = SmallFrame({1.0f});
  frame.pose = Random(5).Pose();
  absl::StatusOr<v1::FrameData> data = EncodeFrame(frame, FrameEncodeOptions{}, false);
  ASSERT_TRUE(data.ok()) << data.status();
  EXPECT_TRUE(data->color().empty());
  EXPECT_TRUE(data->depth().empty());
  absl::StatusOr<Frame> back = DecodeFrame(*data, CameraOf(frame));
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->index, 12u);
  EXPECT_EQ(back->timestamp, 3.25);
  EXPECT_EQ(back->source, "rgb/3.25.png");
  ExpectSamePose(*back->pose, *frame.pose);
  EXPECT_TRUE(back->color.empty());
  EXPECT_TRUE(back->depth.empty());
}

TEST(FrameConversion, EncodeRefusesWrongImageTypes) {
  Frame frame = SmallFrame({1.0f, 2.0f});
  frame.depth.convertTo(frame.depth, CV_16UC1);
  ExpectInvalid(EncodeFrame(frame, FrameEncodeOptions{}).status(),
                {"rgb/3.25.png (frame 12)", "depth image must be 32-bit float"});
  frame = SmallFrame({1.0f, 2.0f});
  frame.color = cv::Mat();
  ExpectInvalid(EncodeFrame(frame, FrameEncodeOptions{}).status(), {"colour image is empty"});
  frame = SmallFrame({1.0f, 2.0f});
  frame.color = cv::Mat(2, 2, CV_8UC3);
  ExpectInvalid(EncodeFrame(frame, FrameEncodeOptions{}).status(), {"2x2", "2x1"});
}

TEST(FrameConversion, RawDecodeErrorsNameTheFrameAndTheSizes) {
  const Frame frame = SmallFrame({1.0f, 2.0f, 3.0f});
  const v1::FrameData good = *EncodeFrame(frame, FrameEncodeOptions{});
  const std::string name = "rgb/3.25.png (frame 12)";
  v1::FrameData data = good;
  data.set_color("short");
  ExpectInvalid(DecodeFrame(data, CameraOf(frame)).status(),
                {name, "FrameData.color has 5 bytes", "raw 3x1 needs 9"});
  data = good;
  data.set_depth(std::string(7, '\0'));
  ExpectInvalid(DecodeFrame(data, CameraOf(frame)).status(), {name, "FrameData.depth has 7 bytes"});
  CameraIntrinsics other = CameraOf(frame);
  other.width = 4;
  ExpectInvalid(DecodeFrame(good, other).status(), {name, "raw 4x1 needs 12"});
  data = good;
  data.set_encoding(static_cast<v1::ImageEncoding>(7));
  ExpectInvalid(DecodeFrame(data, CameraOf(frame)).status(), {name, "FrameData.encoding 7"});
  FrameEncodeOptions bad;
  bad.encoding = v1::IMAGE_ENCODING_UNSPECIFIED;
  ExpectInvalid(bad.Validate(), {"FrameEncodeOptions.encoding"});
}

TEST(FrameConversion, DecodeErrorsNameTheFrame) {
  const Frame frame = SmallFrame({1.0f, 2.0f, 3.0f});
  FrameEncodeOptions png;
  png.encoding = v1::IMAGE_ENCODING_PNG;
  const v1::FrameData good = *EncodeFrame(frame, png);
  const CameraIntrinsics camera = CameraOf(frame);
  const std::string name = "rgb/3.25.png (frame 12)";

  v1::FrameData data = good;
  data.set_color("not an image");
  ExpectInvalid(DecodeFrame(data, camera).status(), {name, "FrameData.color", "does not decode"});

  data = good;
  data.set_depth(data.color());  // an 8-bit colour PNG where the depth should be
  ExpectInvalid(DecodeFrame(data, camera).status(), {name, "16-bit single-channel"});

  data = good;
  data.clear_depth();
  ExpectInvalid(DecodeFrame(data, camera).status(), {name, "FrameData.depth is empty"});

  CameraIntrinsics other = camera;
  other.width = 4;
  ExpectInvalid(DecodeFrame(good, other).status(), {name, "3x1", "camera's is 4x1"});

  data = good;
  data.set_timestamp(std::nan(""));
  ExpectInvalid(DecodeFrame(data, camera).status(), {name, "FrameData.timestamp"});

  data = good;
  ToProto(Eigen::Isometry3d::Identity(), data.mutable_pose());
  data.mutable_pose()->mutable_rows()->RemoveLast();
  ExpectInvalid(DecodeFrame(data, camera).status(), {name, "FrameData.pose", "Pose.rows", "11"});

  data = good;
  data.set_depth_scale(0);
  ExpectInvalid(DecodeFrame(data, camera).status(), {name, "FrameData.depth_scale"});

  data = good;
  data.clear_source();
  data.set_color("x");
  ExpectInvalid(DecodeFrame(data, camera).status(), {"frame 12:"});
}

// ---- candidates and models --------------------------------------------------------------------

TEST(CandidateConversion, RandomCandidatesRoundTripBitForBit) {
  Random random(11);
  for (uint64_t id = 0; id < 5; ++id) {
    const discovery::Candidate candidate = random.Candidate(id * 1000 + 7);
    const v1::CandidateData message = ThroughTheWire<v1::CandidateData>(candidate);
    EXPECT_EQ(message.points_world().size(), candidate.points_world.size() * 12);
    absl::StatusOr<discovery::Candidate> back = FromProto(message);
    ASSERT_TRUE(back.ok()) << back.status();
    ExpectSameCandidate(*back, candidate);
  }
}

TEST(CandidateConversion, PackedPointsAreLittleEndianFloat32) {
  discovery::Candidate c;
  c.points_world = {Eigen::Vector3f(1.0f, -2.0f, 0.5f)};
  c.colors = {{10, 20, 30}};
  v1::CandidateData message;
  ToProto(c, &message);
  // 1.0f = 0x3F800000, -2.0f = 0xC0000000, 0.5f = 0x3F000000, lowest byte first.
  EXPECT_EQ(message.points_world(), std::string("\x00\x00\x80\x3F\x00\x00\x00\xC0\x00\x00\x00\x3F", 12));
  EXPECT_EQ(message.colors(), "\x0A\x14\x1E");
}

TEST(CandidateConversion, DefaultsRoundTripAndAnEmptyMessageIsValid) {
  const discovery::Candidate empty;
  absl::StatusOr<discovery::Candidate> back = FromProto(ThroughTheWire<v1::CandidateData>(empty));
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameCandidate(*back, empty);
  // No pose and no features in the message: identity and nothing computed (frame_kept is
  // false, proto3's default, where the struct's is true).
  back = FromProto(v1::CandidateData());
  ASSERT_TRUE(back.ok()) << back.status();
  discovery::Candidate expected;
  expected.frame_kept = false;
  ExpectSameCandidate(*back, expected);
}

TEST(CandidateConversion, GeometryWrittenWithoutBoundsIsRecomputed) {
  Random random(5);
  const discovery::Candidate candidate = random.Candidate(3);
  v1::CandidateData message = ThroughTheWire<v1::CandidateData>(candidate);
  ASSERT_EQ(message.features().bounds_lo_size(), 3);
  // A record from before the bounds: its geometry reads as not computed, so that
  // ComputeMissingFeatures computes it (bounds included) from the points.
  message.mutable_features()->clear_bounds_lo();
  message.mutable_features()->clear_bounds_hi();
  absl::StatusOr<discovery::Candidate> back = FromProto(message);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_FALSE(back->features.geometry_computed);
  message.mutable_features()->add_bounds_lo(1.0f);
  ExpectInvalid(FromProto(message).status(), {"CandidateFeaturesData.bounds_lo", "has 1 numbers"});
}

TEST(CandidateConversion, MalformedFieldsAreInvalidAndNamed) {
  Random random(12);
  const v1::CandidateData good = ThroughTheWire<v1::CandidateData>(random.Candidate(1));
  ASSERT_TRUE(FromProto(good).ok());

  v1::CandidateData m = good;
  m.mutable_points_world()->push_back('\0');
  ExpectInvalid(FromProto(m).status(), {"CandidateData.points_world", "not a multiple of 12"});

  m = good;
  m.mutable_colors()->pop_back();
  ExpectInvalid(FromProto(m).status(), {"CandidateData.colors", "not a multiple of 3"});

  m = good;
  const float nan = kNanF;
  std::memcpy(m.mutable_points_camera()->data() + 4, &nan, 4);
  ExpectInvalid(FromProto(m).status(), {"CandidateData.points_camera", "point 0", "not finite"});

  m = good;
  m.mutable_features()->mutable_fpfh_1cm()->mutable_descriptors()->resize(33 * 4 * 17 - 4);
  ExpectInvalid(FromProto(m).status(),
                {"CandidateData.features", "fpfh_1cm.descriptors", "multiple of 33 * 4"});

  m = good;
  m.mutable_features()->mutable_fpfh_3mm()->mutable_centres()->resize(12 * 4);
  ExpectInvalid(FromProto(m).status(), {"fpfh_3mm", "4 centres for 5 descriptors"});

  m = good;
  m.mutable_pose()->mutable_rows()->RemoveLast();
  ExpectInvalid(FromProto(m).status(), {"CandidateData.pose", "Pose.rows has 11 numbers"});

  m = good;
  m.set_timestamp(std::nan(""));
  ExpectInvalid(FromProto(m).status(), {"CandidateData.timestamp"});

  m = good;
  m.add_pixels(64 * 48);
  ExpectInvalid(FromProto(m).status(), {"CandidateData.pixels", "outside the 64x48 image"});

  m = good;
  m.set_pixels(1, m.pixels(0));
  ExpectInvalid(FromProto(m).status(), {"CandidateData.pixels", "strictly ascending"});

  m = good;
  m.mutable_features()->mutable_lab_histogram_10()->RemoveLast();
  ExpectInvalid(FromProto(m).status(), {"lab_histogram_10", "999 bins, expected 1000"});

  m = good;
  m.mutable_features()->mutable_extent()->RemoveLast();
  ExpectInvalid(FromProto(m).status(), {"CandidateFeaturesData.extent", "2 numbers, expected 3"});

  m = good;
  m.mutable_support_planes(1)->set_d(std::numeric_limits<float>::infinity());
  ExpectInvalid(FromProto(m).status(), {"CandidateData.support_planes[1]", "not finite"});

  m = good;
  m.mutable_features()->set_occupancy_keys(3, m.features().occupancy_keys(2));
  ExpectInvalid(FromProto(m).status(), {"occupancy_keys", "strictly ascending"});
}

TEST(PointModelConversion, RoundTripsAndChecksColourCount) {
  Random random(13);
  discovery::PointModel model;
  model.points = random.Points(500);
  model.colors = random.Colors(500);
  absl::StatusOr<discovery::PointModel> back = FromProto(ThroughTheWire<v1::PointModelData>(model));
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameBytes(back->points, model.points, "points");
  ExpectSameBytes(back->colors, model.colors, "colors");

  v1::PointModelData message;
  ToProto(model, &message);
  message.mutable_colors()->resize(499 * 3);
  ExpectInvalid(FromProto(message).status(), {"PointModelData.colors", "499 colours for 500 points"});
  message.mutable_points()->resize(5);
  ExpectInvalid(FromProto(message).status(), {"PointModelData.points", "5 bytes"});
}

TEST(PartialModelConversion, RandomModelsRoundTripBitForBit) {
  Random random(14);
  for (int i = 0; i < 3; ++i) {
    discovery::PartialModel model;
    model.sequence_id = random.U64() >> 20;
    model.id = (model.sequence_id << 16) | uint64_t(i);
    uint64_t id = random.U64() >> 8;
    for (int k = 0; k < 6; ++k) model.candidate_ids.push_back(id += 1 + random.Below(50));
    model.first_seen = random.D(0, 1e6);
    model.last_seen = model.first_seen + random.D(0, 100);
    model.model.points = random.Points(300);
    model.model.colors = random.Colors(300);
    model.descriptor = random.Candidate(model.id);
    model.descriptor.points_camera.clear();  // a model has no camera (ModelAsCandidate)

    const v1::PartialModelData message = ThroughTheWire<v1::PartialModelData>(model);
    absl::StatusOr<discovery::PartialModel> back = FromProto(message);
    ASSERT_TRUE(back.ok()) << back.status();
    EXPECT_EQ(back->id, model.id);
    EXPECT_EQ(back->sequence_id, model.sequence_id);
    EXPECT_EQ(back->candidate_ids, model.candidate_ids);
    EXPECT_EQ(back->first_seen, model.first_seen);
    EXPECT_EQ(back->last_seen, model.last_seen);
    ExpectSameBytes(back->model.points, model.model.points, "model points");
    ExpectSameBytes(back->model.colors, model.model.colors, "model colors");
    ExpectSameCandidate(back->descriptor, model.descriptor);
  }
}

// As the local step makes it, the descriptor is the model seen as a candidate: its points are
// sent once and come back on both.
TEST(PartialModelConversion, DescriptorSharingTheModelsPointsCarriesThemOnce) {
  Random random(16);
  discovery::PartialModel model;
  model.id = 7;
  model.candidate_ids = {1, 2};
  model.model.points = random.Points(400);
  model.model.colors = random.Colors(400);
  model.descriptor = random.Candidate(model.id);
  model.descriptor.points_camera.clear();
  const v1::PartialModelData separate = ThroughTheWire<v1::PartialModelData>(model);
  EXPECT_FALSE(separate.descriptor_points_are_model());
  model.descriptor.points_world = model.model.points;
  model.descriptor.colors = model.model.colors;
  const v1::PartialModelData shared = ThroughTheWire<v1::PartialModelData>(model);
  EXPECT_TRUE(shared.descriptor_points_are_model());
  EXPECT_TRUE(shared.global_descriptor().points_world().empty());
  absl::StatusOr<discovery::PartialModel> back = FromProto(shared);
  ASSERT_TRUE(back.ok()) << back.status();
  ExpectSameCandidate(back->descriptor, model.descriptor);
  ExpectSameBytes(back->model.points, model.model.points, "model points");
}

TEST(PartialModelConversion, ErrorsNameTheNestedField) {
  Random random(15);
  discovery::PartialModel model;
  model.candidate_ids = {1, 2, 3};
  model.model.points = random.Points(3);
  model.model.colors = random.Colors(3);
  model.descriptor = random.Candidate(1);
  const v1::PartialModelData good = ThroughTheWire<v1::PartialModelData>(model);
  ASSERT_TRUE(FromProto(good).ok());

  v1::PartialModelData m = good;
  m.mutable_global_descriptor()->mutable_points_world()->resize(13);
  ExpectInvalid(FromProto(m).status(),
                {"PartialModelData.global_descriptor: CandidateData.points_world", "13 bytes"});

  m = good;
  m.mutable_model()->mutable_points()->resize(7);
  ExpectInvalid(FromProto(m).status(), {"PartialModelData.model: PointModelData.points"});

  m = good;
  m.set_candidate_ids(2, 1);
  ExpectInvalid(FromProto(m).status(), {"PartialModelData.candidate_ids", "strictly ascending"});

  m = good;
  m.set_last_seen(std::numeric_limits<double>::infinity());
  ExpectInvalid(FromProto(m).status(), {"PartialModelData.first_seen/last_seen"});
}

TEST(CountersConversion, RoundTripsEveryCounter) {
  discovery::ConstraintCounters counters;
  counters.node["size"] = {10, 7, 3};
  counters.node["app & shape"] = {uint64_t{1} << 40, 5, (uint64_t{1} << 40) - 5};
  counters.edge["overlap"] = {0, 0, 0};
  counters.edge["seq"] = {4, 4, 0};
  const discovery::ConstraintCounters back = FromProto(ThroughTheWire<v1::CountersData>(counters));
  EXPECT_EQ(back.node, counters.node);
  EXPECT_EQ(back.edge, counters.edge);
  EXPECT_TRUE(FromProto(v1::CountersData()).node.empty());
}

}  // namespace
}  // namespace lrod::wire
