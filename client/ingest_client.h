#pragma once
// `lrod ingest`: streams a dataset into the coordinator over one client-streaming Ingest call
// (proto/lrod.proto): an IngestHeader, then every frame in order.
//
// Frames that Θmotion will drop are sent without images, and their images are never decoded or
// encoded: when frames carry poses, a local discovery::MotionSequencer with the stream's motion
// options decides inside Dataset::set_image_filter, before the reader decodes anything (as
// pipeline/pipeline.cc does). The coordinator runs the identical sequencer on the same frames
// from index 0 and is authoritative; the two agree because both see every frame. Frames without
// a pose are sent with images (the coordinator runs visual odometry on them), and once one has
// been seen every later frame is, since the local sequencer no longer mirrors the coordinator's.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "dataset/dataset.h"
#include "discovery/motion_filter.h"
#include "proto/convert.h"
#include "proto/lrod.grpc.pb.h"

namespace lrod::client {

struct IngestClientOptions {
  // Name of the stream, [A-Za-z0-9_.-]{1,64}. Required (no default).
  std::string stream;
  // Θmotion / Θseq of the stream, sent in the header as JSON. The first ingest of a stream
  // fixes them on the coordinator. Default: the paper's (discovery::MotionFilterOptions).
  discovery::MotionFilterOptions motion;
  // How frames are compressed. Default: wire::FrameEncodeOptions (depth 5000 per metre, PNG 1).
  wire::FrameEncodeOptions encode;
  // Threads that compress images. Default 2. Must be >= 1.
  int encode_threads = 2;
  // Most frames read but not yet sent (decoded, compressing, or waiting their turn): bounds
  // memory. 0 (default) = 2 * encode_threads. Must be >= 0.
  int max_frames_in_flight = 0;
  // Send the frames Θmotion drops without images (see above). Default true; false sends every
  // image (for a coordinator that should see them all, or to measure the saving).
  bool prefilter = true;

  absl::Status Validate() const;
};

struct IngestProgress {
  uint64_t frames_read = 0;         // taken from the dataset
  uint64_t frames_sent = 0;         // written to the call, in order
  uint64_t frames_with_images = 0;  // sent with images: the local estimate of frames kept
  std::optional<uint64_t> frames_total;  // Dataset::size_hint
};

// Sends the whole dataset as stream `options.stream` and returns the coordinator's reply (it
// comes once everything is durable). Errors: INVALID_ARGUMENT for bad options; a dataset or
// encoding error names the frame (Frame::source), and the frames before it are still committed
// (the call is closed normally before the error is returned); when the coordinator refuses a
// frame or the call breaks, the coordinator's status (which names the frame). Re-sending a
// stream is a no-op for the frames already stored, so an interrupted ingest is resumed by
// running it again. `progress`, when set, is called after every frame sent, on this thread.
absl::StatusOr<v1::IngestReply> IngestDataset(
    v1::Coordinator::StubInterface& stub, Dataset& dataset, const IngestClientOptions& options,
    const std::function<void(const IngestProgress&)>& progress = {});

// The same with a context the caller prepared (deadline, wait_for_ready, cancellation).
absl::StatusOr<v1::IngestReply> IngestDataset(
    v1::Coordinator::StubInterface& stub, grpc::ClientContext& context, Dataset& dataset,
    const IngestClientOptions& options,
    const std::function<void(const IngestProgress&)>& progress = {});

// Whether `name` is a valid stream name ([A-Za-z0-9_.-]{1,64}).
bool IsValidStreamName(const std::string& name);

}  // namespace lrod::client
