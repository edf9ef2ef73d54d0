#pragma once
// Conversions between the in-memory types (dataset/, discovery/, pipeline/) and their wire and
// storage form in proto/lrod.proto. Every conversion of numbers is exact (float32 and float64
// carried bit for bit), so a partial model that crosses the network or the disk compares equal
// to the original, and results do not depend on where a task ran.

#include <cstdint>
#include <string>

#include <Eigen/Geometry>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "dataset/frame.h"
#include "discovery/bound_expression.h"
#include "discovery/candidate.h"
#include "discovery/local_step.h"
#include "discovery/models.h"
#include "proto/lrod.pb.h"

namespace lrod::wire {

// Poses: 12 numbers, the 3x4 upper part row-major.
void ToProto(const Eigen::Isometry3d& pose, v1::Pose* out);
// INVALID_ARGUMENT unless exactly 12 finite numbers.
absl::StatusOr<Eigen::Isometry3d> FromProto(const v1::Pose& pose);

void ToProto(const CameraIntrinsics& intrinsics, v1::CameraIntrinsics* out);
// INVALID_ARGUMENT for non-positive focal lengths or sizes.
absl::StatusOr<CameraIntrinsics> FromProto(const v1::CameraIntrinsics& intrinsics);

struct FrameEncodeOptions {
  // Depth units per metre in the 16-bit PNG: depth is rounded to 1 / depth_scale metres, and
  // depths beyond 65535 / depth_scale become 0 (no reading). Default 5000 (TUM: 0.2 mm steps,
  // up to 13.1 m), which is lossless for depth that was read from a 5000-per-metre PNG.
  double depth_scale = 5000.0;
  // How the images travel and are stored. Default raw pixels (IMAGE_ENCODING_RAW): PNG cost
  // about a third of `lrod run`'s CPU time on the simulated kitchen (zlib and libpng in a
  // profile) for about a third fewer bytes (1.2 against 1.8 MB a stored frame).
  // IMAGE_ENCODING_PNG for links or disks where bytes cost more than CPU.
  v1::ImageEncoding encoding = v1::IMAGE_ENCODING_RAW;
  // PNG compression level 0-9 for both images (PNG only): lower is faster, larger. Default 1.
  int png_compression = 1;
  absl::Status Validate() const;
};

// Encodes the frame: colour 8-bit 3-channel, depth in 16-bit units of 1 / depth_scale metres,
// as raw pixels or PNGs (options.encoding). `with_images` false sends only index, timestamp,
// pose and source. Labels and ground truth are not carried.
absl::StatusOr<v1::FrameData> EncodeFrame(const Frame& frame, const FrameEncodeOptions& options,
                                          bool with_images = true);
// Decodes what EncodeFrame wrote. INVALID_ARGUMENT naming frame.source (or the index) when an
// image does not decode, has the wrong type, or its size differs from `intrinsics`.
absl::StatusOr<Frame> DecodeFrame(const v1::FrameData& data, const CameraIntrinsics& intrinsics);
// For a frame with IMAGE_ENCODING_RAW images: whether DecodeFrame would accept their sizes,
// which is all it checks of raw pixels (any bytes are an image), so the coordinator can vet a
// frame at ingest without decoding it. The same INVALID_ARGUMENT as DecodeFrame.
absl::Status CheckRawImageSizes(const v1::FrameData& data, const CameraIntrinsics& intrinsics);

void ToProto(const discovery::Candidate& candidate, v1::CandidateData* out);
absl::StatusOr<discovery::Candidate> FromProto(const v1::CandidateData& data);

void ToProto(const discovery::PointModel& model, v1::PointModelData* out);
absl::StatusOr<discovery::PointModel> FromProto(const v1::PointModelData& data);

void ToProto(const discovery::PartialModel& model, v1::PartialModelData* out);
absl::StatusOr<discovery::PartialModel> FromProto(const v1::PartialModelData& data);

void ToProto(const discovery::ConstraintCounters& counters, v1::CountersData* out);
discovery::ConstraintCounters FromProto(const v1::CountersData& data);

}  // namespace lrod::wire
