#include "proto/convert.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "dataset/reader_common.h"

namespace lrod::wire {
namespace {

// Packed fields are float32 / uint8 arrays copied as they lie in memory, which is their
// little-endian wire form only on a little-endian machine.
static_assert(std::endian::native == std::endian::little,
              "packed float32 fields are little-endian: add byte swapping for this machine");
static_assert(sizeof(Eigen::Vector3f) == 12, "Vector3f must be 3 packed floats");
static_assert(sizeof(std::array<uint8_t, 3>) == 3, "colours must be 3 packed bytes");
static_assert(sizeof(std::array<float, 33>) == 33 * 4, "FPFH descriptors must be 33 packed floats");

constexpr size_t kLab6Bins = 6 * 6 * 6;
constexpr size_t kLab10Bins = 10 * 10 * 10;

absl::Status WithContext(const absl::Status& status, std::string_view context) {
  if (status.ok()) return status;
  return absl::Status(status.code(),
                      absl::StrCat(std::string(context), ": ", std::string(status.message())));
}

absl::Status Invalid(std::string_view field, std::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(std::string(field), " ", std::string(what)));
}

template <typename T>
std::string Pack(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

// `unit` says what one element is ("12 (float32 x, y, z)"), for the error message.
template <typename T>
absl::StatusOr<std::vector<T>> Unpack(const std::string& bytes, std::string_view field,
                                      std::string_view unit) {
  if (bytes.size() % sizeof(T) != 0) {
    return Invalid(field, absl::StrCat("has ", bytes.size(), " bytes, not a multiple of ",
                                       std::string(unit)));
  }
  std::vector<T> values(bytes.size() / sizeof(T));
  if (!values.empty()) std::memcpy(static_cast<void*>(values.data()), bytes.data(), bytes.size());
  return values;
}

absl::StatusOr<std::vector<Eigen::Vector3f>> UnpackPoints(const std::string& bytes,
                                                          std::string_view field) {
  absl::StatusOr<std::vector<Eigen::Vector3f>> points =
      Unpack<Eigen::Vector3f>(bytes, field, "12 (float32 x, y, z)");
  if (!points.ok()) return points;
  for (size_t i = 0; i < points->size(); ++i) {
    if (!(*points)[i].allFinite()) {
      return Invalid(field, absl::StrCat("point ", i, " is not finite"));
    }
  }
  return points;
}

absl::StatusOr<std::vector<std::array<uint8_t, 3>>> UnpackColors(const std::string& bytes,
                                                                 std::string_view field) {
  return Unpack<std::array<uint8_t, 3>>(bytes, field, "3 (r, g, b bytes)");
}

template <typename Repeated>
void SetVector3(const Eigen::Vector3f& v, Repeated* out) {
  out->Clear();
  for (int i = 0; i < 3; ++i) out->Add(v[i]);
}

template <typename Repeated>
absl::StatusOr<Eigen::Vector3f> GetVector3(const Repeated& values, std::string_view field) {
  if (values.size() != 3) {
    return Invalid(field, absl::StrCat("has ", values.size(), " numbers, expected 3"));
  }
  return Eigen::Vector3f(values[0], values[1], values[2]);
}

// A histogram is absent (not computed) or has exactly `bins` entries.
absl::StatusOr<std::vector<float>> GetHistogram(const google::protobuf::RepeatedField<float>& values,
                                                size_t bins, std::string_view field) {
  if (!values.empty() && static_cast<size_t>(values.size()) != bins) {
    return Invalid(field, absl::StrCat("has ", values.size(), " bins, expected ", bins, " or none"));
  }
  return std::vector<float>(values.begin(), values.end());
}

bool Finite(double value) { return std::isfinite(value); }

// "<source> (frame N)", or "frame N" without a source.
std::string FrameName(const std::string& source, uint64_t index) {
  return source.empty() ? absl::StrCat("frame ", index)
                        : absl::StrCat(source, " (frame ", index, ")");
}

std::string DescribeType(const cv::Mat& image) {
  return absl::StrCat(image.channels(), " channel(s) of ", image.elemSize1() * 8, "-bit");
}

absl::StatusOr<std::string> EncodePng(const cv::Mat& image, int compression,
                                      std::string_view what) {
  std::vector<uchar> buffer;
  try {
    if (!cv::imencode(".png", image, buffer, {cv::IMWRITE_PNG_COMPRESSION, compression})) {
      return absl::InternalError(absl::StrCat("the ", std::string(what), " image did not encode"));
    }
  } catch (const cv::Exception& e) {
    return absl::InternalError(
        absl::StrCat("the ", std::string(what), " image did not encode: ", e.what()));
  }
  return std::string(buffer.begin(), buffer.end());
}

// The pixels of a continuous or strided 8-bit 3-channel or 16-bit 1-channel image, rows top
// to bottom; 16-bit values little-endian.
std::string RawBytes(const cv::Mat& image) {
  const size_t row_bytes = static_cast<size_t>(image.cols) * image.elemSize();
  std::string out(row_bytes * static_cast<size_t>(image.rows), '\0');
  for (int r = 0; r < image.rows; ++r) {
    char* dst = out.data() + row_bytes * static_cast<size_t>(r);
    if (image.elemSize1() == 2) {
      const uint16_t* row = image.ptr<uint16_t>(r);
      for (int c = 0; c < image.cols * image.channels(); ++c) {
        dst[2 * c] = static_cast<char>(row[c] & 0xff);
        dst[2 * c + 1] = static_cast<char>(row[c] >> 8);
      }
    } else {
      std::memcpy(dst, image.ptr<uint8_t>(r), row_bytes);
    }
  }
  return out;
}

// The image as stored (no conversion); empty when the bytes do not decode.
cv::Mat DecodeImage(const std::string& bytes) {
  try {
    const cv::Mat buffer(1, static_cast<int>(bytes.size()), CV_8UC1,
                         const_cast<char*>(bytes.data()));
    return cv::imdecode(buffer, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    return cv::Mat();
  }
}

// Metres to raw units: round(d * scale); 0 for no reading, non-finite, non-positive, and for
// depths that do not fit below 65535 (which readers take as "no reading" too).
uint16_t RawDepthUnits(float metres, double depth_scale) {
  const double d = metres;
  if (!(d > 0) || !std::isfinite(d)) return 0;  // NaN fails d > 0
  const double units = d * depth_scale;
  if (!(units < 65534.5)) return 0;  // std::round would give 65535 or more
  // std::round for units >= 0 without the libm call: the whole part, plus one from a half up
  // (units - whole is exact).
  const uint32_t whole = static_cast<uint32_t>(units);
  return static_cast<uint16_t>(whole + (units - static_cast<double>(whole) >= 0.5 ? 1u : 0u));
}

cv::Mat MetresToRawDepth(const cv::Mat& metres, double depth_scale) {
  cv::Mat raw(metres.size(), CV_16UC1);
  for (int r = 0; r < metres.rows; ++r) {
    const float* in = metres.ptr<float>(r);
    uint16_t* out = raw.ptr<uint16_t>(r);
    for (int c = 0; c < metres.cols; ++c) out[c] = RawDepthUnits(in[c], depth_scale);
  }
  return raw;
}

// RawBytes(MetresToRawDepth(metres, depth_scale)) in one pass.
std::string RawDepthBytes(const cv::Mat& metres, double depth_scale) {
  std::string out(static_cast<size_t>(metres.rows) * static_cast<size_t>(metres.cols) * 2, '\0');
  char* dst = out.data();
  for (int r = 0; r < metres.rows; ++r) {
    const float* in = metres.ptr<float>(r);
    for (int c = 0; c < metres.cols; ++c) {
      const uint16_t units = RawDepthUnits(in[c], depth_scale);
      *dst++ = static_cast<char>(units & 0xff);
      *dst++ = static_cast<char>(units >> 8);
    }
  }
  return out;
}

void ToProto(const discovery::FpfhSet& fpfh, v1::FpfhData* out) {
  out->set_voxel_size(fpfh.voxel_size);
  out->set_centres(Pack(fpfh.centres));
  out->set_descriptors(Pack(fpfh.descriptors));
}

absl::StatusOr<discovery::FpfhSet> FromProto(const v1::FpfhData& data, std::string_view field) {
  discovery::FpfhSet fpfh;
  fpfh.voxel_size = data.voxel_size();
  absl::StatusOr<std::vector<Eigen::Vector3f>> centres =
      UnpackPoints(data.centres(), absl::StrCat(std::string(field), ".centres"));
  if (!centres.ok()) return centres.status();
  absl::StatusOr<std::vector<std::array<float, 33>>> descriptors = Unpack<std::array<float, 33>>(
      data.descriptors(), absl::StrCat(std::string(field), ".descriptors"),
      "33 * 4 (33 float32 bins)");
  if (!descriptors.ok()) return descriptors.status();
  if (centres->size() != descriptors->size()) {
    return Invalid(field, absl::StrCat("has ", centres->size(), " centres for ",
                                       descriptors->size(), " descriptors"));
  }
  fpfh.centres = std::move(*centres);
  fpfh.descriptors = std::move(*descriptors);
  return fpfh;
}

void ToProto(const discovery::CandidateFeatures& f, v1::CandidateFeaturesData* out) {
  out->mutable_lab_histogram_6()->Assign(f.lab_histogram_6.begin(), f.lab_histogram_6.end());
  out->mutable_lab_histogram_10()->Assign(f.lab_histogram_10.begin(), f.lab_histogram_10.end());
  ToProto(f.fpfh_1cm, out->mutable_fpfh_1cm());
  ToProto(f.fpfh_3mm, out->mutable_fpfh_3mm());
  SetVector3(f.extent, out->mutable_extent());
  SetVector3(Eigen::Vector3f(f.shape.linearity, f.shape.planarity, f.shape.scatterness),
             out->mutable_shape());
  SetVector3(f.eigenvalues, out->mutable_eigenvalues());
  SetVector3(f.centroid_world, out->mutable_centroid_world());
  out->set_num_points(f.num_points);
  out->set_geometry_computed(f.geometry_computed);
  out->set_occupancy_voxel_size(f.occupancy.voxel_size);
  out->mutable_occupancy_keys()->Assign(f.occupancy.keys.begin(), f.occupancy.keys.end());
  SetVector3(f.bounds_lo, out->mutable_bounds_lo());
  SetVector3(f.bounds_hi, out->mutable_bounds_hi());
  out->set_mean_lab_computed(f.mean_lab_computed);
  if (f.mean_lab_computed) SetVector3(f.mean_lab, out->mutable_mean_lab());
  if (f.trimmed_box_fraction >= 0.0f) {
    out->set_trimmed_box_computed(true);
    out->set_trimmed_box_fraction(f.trimmed_box_fraction);
    out->set_trimmed_box_valid(f.trimmed_box_valid);
    SetVector3(f.trimmed_lo, out->mutable_trimmed_lo());
    SetVector3(f.trimmed_hi, out->mutable_trimmed_hi());
  }
}

absl::StatusOr<discovery::CandidateFeatures> FromProto(const v1::CandidateFeaturesData& data) {
  discovery::CandidateFeatures f;
  absl::StatusOr<std::vector<float>> lab6 =
      GetHistogram(data.lab_histogram_6(), kLab6Bins, "CandidateFeaturesData.lab_histogram_6");
  if (!lab6.ok()) return lab6.status();
  absl::StatusOr<std::vector<float>> lab10 =
      GetHistogram(data.lab_histogram_10(), kLab10Bins, "CandidateFeaturesData.lab_histogram_10");
  if (!lab10.ok()) return lab10.status();
  f.lab_histogram_6 = std::move(*lab6);
  f.lab_histogram_10 = std::move(*lab10);
  absl::StatusOr<discovery::FpfhSet> fpfh_1cm =
      FromProto(data.fpfh_1cm(), "CandidateFeaturesData.fpfh_1cm");
  if (!fpfh_1cm.ok()) return fpfh_1cm.status();
  absl::StatusOr<discovery::FpfhSet> fpfh_3mm =
      FromProto(data.fpfh_3mm(), "CandidateFeaturesData.fpfh_3mm");
  if (!fpfh_3mm.ok()) return fpfh_3mm.status();
  f.fpfh_1cm = std::move(*fpfh_1cm);
  f.fpfh_3mm = std::move(*fpfh_3mm);
  absl::StatusOr<Eigen::Vector3f> extent = GetVector3(data.extent(), "CandidateFeaturesData.extent");
  if (!extent.ok()) return extent.status();
  absl::StatusOr<Eigen::Vector3f> shape = GetVector3(data.shape(), "CandidateFeaturesData.shape");
  if (!shape.ok()) return shape.status();
  absl::StatusOr<Eigen::Vector3f> eigenvalues =
      GetVector3(data.eigenvalues(), "CandidateFeaturesData.eigenvalues");
  if (!eigenvalues.ok()) return eigenvalues.status();
  absl::StatusOr<Eigen::Vector3f> centroid =
      GetVector3(data.centroid_world(), "CandidateFeaturesData.centroid_world");
  if (!centroid.ok()) return centroid.status();
  f.extent = *extent;
  f.shape = {(*shape)[0], (*shape)[1], (*shape)[2]};
  f.eigenvalues = *eigenvalues;
  f.centroid_world = *centroid;
  f.num_points = data.num_points();
  f.geometry_computed = data.geometry_computed();
  if (data.bounds_lo_size() == 0 && data.bounds_hi_size() == 0) {
    f.geometry_computed = false;  // written before the bounds existed: recomputed from the points
  } else {
    absl::StatusOr<Eigen::Vector3f> lo = GetVector3(data.bounds_lo(), "CandidateFeaturesData.bounds_lo");
    if (!lo.ok()) return lo.status();
    absl::StatusOr<Eigen::Vector3f> hi = GetVector3(data.bounds_hi(), "CandidateFeaturesData.bounds_hi");
    if (!hi.ok()) return hi.status();
    f.bounds_lo = *lo;
    f.bounds_hi = *hi;
  }
  if (data.mean_lab_computed()) {
    absl::StatusOr<Eigen::Vector3f> lab = GetVector3(data.mean_lab(), "CandidateFeaturesData.mean_lab");
    if (!lab.ok()) return lab.status();
    f.mean_lab = *lab;
    f.mean_lab_computed = true;
  }
  if (data.trimmed_box_computed()) {
    if (!(data.trimmed_box_fraction() >= 0.0f && data.trimmed_box_fraction() < 0.25f)) {
      return Invalid("CandidateFeaturesData.trimmed_box_fraction",
                     absl::StrCat("must lie in [0, 0.25), got ", data.trimmed_box_fraction()));
    }
    absl::StatusOr<Eigen::Vector3f> lo = GetVector3(data.trimmed_lo(), "CandidateFeaturesData.trimmed_lo");
    if (!lo.ok()) return lo.status();
    absl::StatusOr<Eigen::Vector3f> hi = GetVector3(data.trimmed_hi(), "CandidateFeaturesData.trimmed_hi");
    if (!hi.ok()) return hi.status();
    f.trimmed_box_fraction = data.trimmed_box_fraction();
    f.trimmed_box_valid = data.trimmed_box_valid();
    f.trimmed_lo = *lo;
    f.trimmed_hi = *hi;
  }
  f.occupancy.voxel_size = data.occupancy_voxel_size();
  f.occupancy.keys.assign(data.occupancy_keys().begin(), data.occupancy_keys().end());
  for (size_t i = 1; i < f.occupancy.keys.size(); ++i) {
    if (f.occupancy.keys[i] <= f.occupancy.keys[i - 1]) {
      return Invalid("CandidateFeaturesData.occupancy_keys",
                     absl::StrCat("must be strictly ascending; entry ", i, " is not"));
    }
  }
  return f;
}

}  // namespace

void ToProto(const Eigen::Isometry3d& pose, v1::Pose* out) {
  out->clear_rows();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) out->add_rows(pose.matrix()(r, c));
  }
}

absl::StatusOr<Eigen::Isometry3d> FromProto(const v1::Pose& pose) {
  if (pose.rows_size() != 12) {
    return Invalid("Pose.rows", absl::StrCat("has ", pose.rows_size(),
                                             " numbers, expected 12 (3x4, row-major)"));
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  for (int i = 0; i < 12; ++i) {
    if (!Finite(pose.rows(i))) {
      return Invalid("Pose.rows", absl::StrCat("[", i, "] is not finite (", pose.rows(i), ")"));
    }
    out.matrix()(i / 4, i % 4) = pose.rows(i);
  }
  return out;
}

void ToProto(const CameraIntrinsics& intrinsics, v1::CameraIntrinsics* out) {
  out->set_fx(intrinsics.fx);
  out->set_fy(intrinsics.fy);
  out->set_cx(intrinsics.cx);
  out->set_cy(intrinsics.cy);
  out->set_width(intrinsics.width);
  out->set_height(intrinsics.height);
  out->set_depth_scale(intrinsics.depth_scale);
}

absl::StatusOr<CameraIntrinsics> FromProto(const v1::CameraIntrinsics& intrinsics) {
  for (auto [name, value] : {std::pair{"fx", intrinsics.fx()}, std::pair{"fy", intrinsics.fy()}}) {
    if (!(value > 0) || !Finite(value)) {
      return Invalid(absl::StrCat("CameraIntrinsics.", name), absl::StrCat("must be > 0, got ", value));
    }
  }
  for (auto [name, value] : {std::pair{"cx", intrinsics.cx()}, std::pair{"cy", intrinsics.cy()}}) {
    if (!Finite(value)) {
      return Invalid(absl::StrCat("CameraIntrinsics.", name), absl::StrCat("is not finite (", value, ")"));
    }
  }
  for (auto [name, value] :
       {std::pair{"width", intrinsics.width()}, std::pair{"height", intrinsics.height()}}) {
    if (value <= 0) {
      return Invalid(absl::StrCat("CameraIntrinsics.", name), absl::StrCat("must be > 0, got ", value));
    }
  }
  CameraIntrinsics out;
  out.fx = intrinsics.fx();
  out.fy = intrinsics.fy();
  out.cx = intrinsics.cx();
  out.cy = intrinsics.cy();
  out.width = intrinsics.width();
  out.height = intrinsics.height();
  if (intrinsics.depth_scale() != 0) {  // 0 = not given: keep the default
    if (!(intrinsics.depth_scale() > 0) || !Finite(intrinsics.depth_scale())) {
      return Invalid("CameraIntrinsics.depth_scale",
                     absl::StrCat("must be > 0 (or 0 for the default), got ", intrinsics.depth_scale()));
    }
    out.depth_scale = intrinsics.depth_scale();
  }
  return out;
}

absl::Status FrameEncodeOptions::Validate() const {
  if (!(depth_scale > 0) || !std::isfinite(depth_scale)) {
    return absl::InvalidArgumentError(
        absl::StrCat("FrameEncodeOptions.depth_scale must be > 0, got ", depth_scale));
  }
  if (encoding != v1::IMAGE_ENCODING_RAW && encoding != v1::IMAGE_ENCODING_PNG) {
    return absl::InvalidArgumentError(absl::StrCat(
        "FrameEncodeOptions.encoding must be IMAGE_ENCODING_RAW or IMAGE_ENCODING_PNG, got ",
        static_cast<int>(encoding)));
  }
  if (png_compression < 0 || png_compression > 9) {
    return absl::InvalidArgumentError(
        absl::StrCat("FrameEncodeOptions.png_compression must be 0-9, got ", png_compression));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::FrameData> EncodeFrame(const Frame& frame, const FrameEncodeOptions& options,
                                          bool with_images) {
  if (absl::Status valid = options.Validate(); !valid.ok()) return valid;
  v1::FrameData data;
  data.set_index(frame.index);
  data.set_timestamp(frame.timestamp);
  data.set_source(frame.source);
  data.set_depth_scale(options.depth_scale);
  if (frame.pose) ToProto(*frame.pose, data.mutable_pose());
  if (!with_images) return data;

  const std::string name = FrameName(frame.source, frame.index);
  if (frame.color.empty() || frame.depth.empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": cannot encode the images: the ", frame.color.empty() ? "colour" : "depth",
        " image is empty"));
  }
  if (frame.color.type() != CV_8UC3) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": the colour image must be 8-bit 3-channel, got ", DescribeType(frame.color)));
  }
  if (frame.depth.type() != CV_32FC1) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": the depth image must be 32-bit float metres, got ", DescribeType(frame.depth)));
  }
  if (frame.color.size() != frame.depth.size()) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": the colour image is ", frame.color.cols, "x", frame.color.rows,
        " but the depth image is ", frame.depth.cols, "x", frame.depth.rows));
  }
  if (options.encoding == v1::IMAGE_ENCODING_RAW) {
    data.set_encoding(v1::IMAGE_ENCODING_RAW);
    data.set_color(RawBytes(frame.color));
    data.set_depth(RawDepthBytes(frame.depth, options.depth_scale));
    return data;
  }
  const cv::Mat raw_depth = MetresToRawDepth(frame.depth, options.depth_scale);
  data.set_encoding(v1::IMAGE_ENCODING_PNG);
  absl::StatusOr<std::string> color = EncodePng(frame.color, options.png_compression, "colour");
  if (!color.ok()) return WithContext(color.status(), name);
  absl::StatusOr<std::string> depth = EncodePng(raw_depth, options.png_compression, "depth");
  if (!depth.ok()) return WithContext(depth.status(), name);
  data.set_color(std::move(*color));
  data.set_depth(std::move(*depth));
  return data;
}

absl::Status CheckRawImageSizes(const v1::FrameData& data, const CameraIntrinsics& intrinsics) {
  const size_t pixels = static_cast<size_t>(intrinsics.width) * static_cast<size_t>(intrinsics.height);
  auto check_bytes = [&](const std::string& bytes, size_t per_pixel, std::string_view what) {
    if (bytes.size() == pixels * per_pixel) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(
        FrameName(data.source(), data.index()), ": FrameData.", std::string(what), " has ", bytes.size(),
        " bytes, but raw ", intrinsics.width, "x", intrinsics.height, " needs ", pixels * per_pixel));
  };
  LROD_RETURN_IF_ERROR(check_bytes(data.color(), 3, "color"));
  return check_bytes(data.depth(), 2, "depth");
}

absl::StatusOr<Frame> DecodeFrame(const v1::FrameData& data, const CameraIntrinsics& intrinsics) {
  const std::string name = FrameName(data.source(), data.index());
  Frame frame;
  frame.index = data.index();
  frame.timestamp = data.timestamp();
  frame.source = data.source();
  if (!Finite(data.timestamp())) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": FrameData.timestamp is not finite (", data.timestamp(), ")"));
  }
  if (data.has_pose()) {
    absl::StatusOr<Eigen::Isometry3d> pose = FromProto(data.pose());
    if (!pose.ok()) return WithContext(pose.status(), absl::StrCat(name, ": FrameData.pose"));
    frame.pose = *pose;
  }
  if (data.color().empty() && data.depth().empty()) return frame;  // sent without images
  if (data.color().empty() || data.depth().empty()) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": FrameData.", data.color().empty() ? "color" : "depth", " is empty but FrameData.",
        data.color().empty() ? "depth" : "color", " is not"));
  }
  if (!(data.depth_scale() > 0) || !Finite(data.depth_scale())) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": FrameData.depth_scale must be > 0, got ", data.depth_scale()));
  }
  auto check_size = [&](const cv::Mat& image, std::string_view what) -> absl::Status {
    if (image.cols == intrinsics.width && image.rows == intrinsics.height) return absl::OkStatus();
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": the ", std::string(what), " image is ", image.cols, "x", image.rows,
        ", the camera's is ", intrinsics.width, "x", intrinsics.height));
  };

  const bool raw = data.encoding() == v1::IMAGE_ENCODING_RAW;
  if (!raw && data.encoding() != v1::IMAGE_ENCODING_PNG &&
      data.encoding() != v1::IMAGE_ENCODING_UNSPECIFIED) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": FrameData.encoding ", static_cast<int>(data.encoding()),
                     " is not one this version knows (PNG 1, raw 2)"));
  }
  if (raw) {
    LROD_RETURN_IF_ERROR(CheckRawImageSizes(data, intrinsics));
    const size_t pixels = static_cast<size_t>(intrinsics.width) * static_cast<size_t>(intrinsics.height);
    frame.color = cv::Mat(intrinsics.height, intrinsics.width, CV_8UC3);
    std::memcpy(frame.color.data, data.color().data(), data.color().size());
    cv::Mat raw_depth(intrinsics.height, intrinsics.width, CV_16UC1);
    for (size_t i = 0; i < pixels; ++i) {  // little-endian whatever the host
      const auto* b = reinterpret_cast<const uint8_t*>(data.depth().data()) + 2 * i;
      reinterpret_cast<uint16_t*>(raw_depth.data)[i] = static_cast<uint16_t>(b[0] | (b[1] << 8));
    }
    frame.depth = dataset_internal::RawDepthToMetres(raw_depth, data.depth_scale());
    return frame;
  }

  cv::Mat color = DecodeImage(data.color());
  if (color.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": FrameData.color (", data.color().size(), " bytes) does not decode"));
  }
  if (color.type() != CV_8UC3) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": the colour image must be 8-bit 3-channel, got ", DescribeType(color)));
  }
  if (absl::Status s = check_size(color, "colour"); !s.ok()) return s;

  cv::Mat raw_depth = DecodeImage(data.depth());
  if (raw_depth.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(name, ": FrameData.depth (", data.depth().size(), " bytes) does not decode"));
  }
  if (raw_depth.type() != CV_16UC1) {
    return absl::InvalidArgumentError(absl::StrCat(
        name, ": the depth image must be 16-bit single-channel, got ", DescribeType(raw_depth)));
  }
  if (absl::Status s = check_size(raw_depth, "depth"); !s.ok()) return s;

  frame.color = std::move(color);
  // The readers' own conversion, so a frame read from a PNG comes back bit for bit.
  frame.depth = dataset_internal::RawDepthToMetres(raw_depth, data.depth_scale());
  return frame;
}

void ToProto(const discovery::Candidate& candidate, v1::CandidateData* out) {
  out->set_id(candidate.id);
  out->set_frame_id(candidate.frame_id);
  out->set_sequence_id(candidate.sequence_id);
  out->set_timestamp(candidate.timestamp);
  out->set_frame_kept(candidate.frame_kept);
  out->set_image_width(candidate.image_width);
  out->set_image_height(candidate.image_height);
  out->mutable_pixels()->Assign(candidate.pixels.begin(), candidate.pixels.end());
  out->set_points_camera(Pack(candidate.points_camera));
  out->set_points_world(Pack(candidate.points_world));
  out->set_colors(Pack(candidate.colors));
  ToProto(candidate.pose, out->mutable_pose());
  out->clear_support_planes();
  for (const discovery::SupportPlane& plane : candidate.support_planes) {
    v1::SupportPlaneData* p = out->add_support_planes();
    SetVector3(plane.normal, p->mutable_normal());
    p->set_d(plane.d);
    p->set_vertical(plane.vertical);
    p->set_inliers(plane.inliers);
  }
  out->set_objectness(candidate.objectness);
  ToProto(candidate.features, out->mutable_features());
}

absl::StatusOr<discovery::Candidate> FromProto(const v1::CandidateData& data) {
  discovery::Candidate c;
  c.id = data.id();
  c.frame_id = data.frame_id();
  c.sequence_id = data.sequence_id();
  if (!Finite(data.timestamp())) {
    return Invalid("CandidateData.timestamp", absl::StrCat("is not finite (", data.timestamp(), ")"));
  }
  c.timestamp = data.timestamp();
  c.frame_kept = data.frame_kept();
  if (data.image_width() < 0 || data.image_height() < 0) {
    return Invalid("CandidateData.image_width/image_height",
                   absl::StrCat("must be >= 0, got ", data.image_width(), "x", data.image_height()));
  }
  c.image_width = data.image_width();
  c.image_height = data.image_height();
  const uint64_t image_pixels = uint64_t(c.image_width) * uint64_t(c.image_height);
  c.pixels.assign(data.pixels().begin(), data.pixels().end());
  for (size_t i = 0; i < c.pixels.size(); ++i) {
    if (c.pixels[i] >= image_pixels) {
      return Invalid("CandidateData.pixels",
                     absl::StrCat("[", i, "] = ", c.pixels[i], " lies outside the ", c.image_width,
                                  "x", c.image_height, " image"));
    }
    if (i > 0 && c.pixels[i] <= c.pixels[i - 1]) {
      return Invalid("CandidateData.pixels", absl::StrCat("must be strictly ascending; entry ", i, " is not"));
    }
  }
  absl::StatusOr<std::vector<Eigen::Vector3f>> camera =
      UnpackPoints(data.points_camera(), "CandidateData.points_camera");
  if (!camera.ok()) return camera.status();
  absl::StatusOr<std::vector<Eigen::Vector3f>> world =
      UnpackPoints(data.points_world(), "CandidateData.points_world");
  if (!world.ok()) return world.status();
  absl::StatusOr<std::vector<std::array<uint8_t, 3>>> colors =
      UnpackColors(data.colors(), "CandidateData.colors");
  if (!colors.ok()) return colors.status();
  c.points_camera = std::move(*camera);
  c.points_world = std::move(*world);
  c.colors = std::move(*colors);
  if (data.has_pose()) {  // absent: identity, the default
    absl::StatusOr<Eigen::Isometry3d> pose = FromProto(data.pose());
    if (!pose.ok()) return WithContext(pose.status(), "CandidateData.pose");
    c.pose = *pose;
  }
  for (int i = 0; i < data.support_planes_size(); ++i) {
    const v1::SupportPlaneData& p = data.support_planes(i);
    const std::string field = absl::StrCat("CandidateData.support_planes[", i, "]");
    absl::StatusOr<Eigen::Vector3f> normal = GetVector3(p.normal(), absl::StrCat(field, ".normal"));
    if (!normal.ok()) return normal.status();
    if (!normal->allFinite() || !Finite(p.d())) return Invalid(field, "is not finite");
    discovery::SupportPlane plane;
    plane.normal = *normal;
    plane.d = p.d();
    plane.vertical = p.vertical();
    plane.inliers = p.inliers();
    c.support_planes.push_back(plane);
  }
  c.objectness = data.objectness();
  if (data.has_features()) {  // absent: nothing computed, the default
    absl::StatusOr<discovery::CandidateFeatures> features = FromProto(data.features());
    if (!features.ok()) return WithContext(features.status(), "CandidateData.features");
    c.features = std::move(*features);
  }
  return c;
}

void ToProto(const discovery::PointModel& model, v1::PointModelData* out) {
  out->set_points(Pack(model.points));
  out->set_colors(Pack(model.colors));
}

absl::StatusOr<discovery::PointModel> FromProto(const v1::PointModelData& data) {
  absl::StatusOr<std::vector<Eigen::Vector3f>> points =
      UnpackPoints(data.points(), "PointModelData.points");
  if (!points.ok()) return points.status();
  absl::StatusOr<std::vector<std::array<uint8_t, 3>>> colors =
      UnpackColors(data.colors(), "PointModelData.colors");
  if (!colors.ok()) return colors.status();
  if (colors->size() != points->size()) {
    return Invalid("PointModelData.colors", absl::StrCat("has ", colors->size(), " colours for ",
                                                         points->size(), " points"));
  }
  discovery::PointModel model;
  model.points = std::move(*points);
  model.colors = std::move(*colors);
  return model;
}

void ToProto(const discovery::PartialModel& model, v1::PartialModelData* out) {
  out->set_id(model.id);
  out->set_sequence_id(model.sequence_id);
  out->mutable_candidate_ids()->Assign(model.candidate_ids.begin(), model.candidate_ids.end());
  out->set_first_seen(model.first_seen);
  out->set_last_seen(model.last_seen);
  ToProto(model.model, out->mutable_model());
  ToProto(model.descriptor, out->mutable_global_descriptor());
  // The descriptor is normally the model itself seen as a candidate (ModelAsCandidate): its
  // points are then not carried twice.
  if (model.descriptor.points_world == model.model.points && model.descriptor.colors == model.model.colors &&
      !model.model.points.empty()) {
    out->mutable_global_descriptor()->clear_points_world();
    out->mutable_global_descriptor()->clear_colors();
    out->set_descriptor_points_are_model(true);
  }
}

absl::StatusOr<discovery::PartialModel> FromProto(const v1::PartialModelData& data) {
  discovery::PartialModel model;
  model.id = data.id();
  model.sequence_id = data.sequence_id();
  model.candidate_ids.assign(data.candidate_ids().begin(), data.candidate_ids().end());
  for (size_t i = 1; i < model.candidate_ids.size(); ++i) {
    if (model.candidate_ids[i] <= model.candidate_ids[i - 1]) {
      return Invalid("PartialModelData.candidate_ids",
                     absl::StrCat("must be strictly ascending; entry ", i, " is not"));
    }
  }
  if (!Finite(data.first_seen()) || !Finite(data.last_seen())) {
    return Invalid("PartialModelData.first_seen/last_seen",
                   absl::StrCat("must be finite, got ", data.first_seen(), " and ", data.last_seen()));
  }
  model.first_seen = data.first_seen();
  model.last_seen = data.last_seen();
  absl::StatusOr<discovery::PointModel> points = FromProto(data.model());
  if (!points.ok()) return WithContext(points.status(), "PartialModelData.model");
  model.model = std::move(*points);
  absl::StatusOr<discovery::Candidate> descriptor = FromProto(data.global_descriptor());
  if (!descriptor.ok()) return WithContext(descriptor.status(), "PartialModelData.global_descriptor");
  model.descriptor = std::move(*descriptor);
  if (data.descriptor_points_are_model()) {
    if (!model.descriptor.points_world.empty()) {
      return Invalid("PartialModelData.global_descriptor.points_world",
                     "must be empty when descriptor_points_are_model is set");
    }
    model.descriptor.points_world = model.model.points;
    model.descriptor.colors = model.model.colors;
  }
  return model;
}

void ToProto(const discovery::ConstraintCounters& counters, v1::CountersData* out) {
  auto copy = [](const std::map<std::string, discovery::ConstraintCounter>& from,
                 google::protobuf::Map<std::string, v1::CounterData>* to) {
    to->clear();
    for (const auto& [name, counter] : from) {
      v1::CounterData& data = (*to)[name];
      data.set_evaluations(counter.evaluations);
      data.set_passes(counter.passes);
      data.set_rejections(counter.rejections);
    }
  };
  copy(counters.node, out->mutable_node());
  copy(counters.edge, out->mutable_edge());
}

discovery::ConstraintCounters FromProto(const v1::CountersData& data) {
  auto copy = [](const google::protobuf::Map<std::string, v1::CounterData>& from,
                 std::map<std::string, discovery::ConstraintCounter>* to) {
    for (const auto& [name, counter] : from) {
      (*to)[name] = {counter.evaluations(), counter.passes(), counter.rejections()};
    }
  };
  discovery::ConstraintCounters counters;
  copy(data.node(), &counters.node);
  copy(data.edge(), &counters.edge);
  return counters;
}

}  // namespace lrod::wire
