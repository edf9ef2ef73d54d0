#include "client/ingest_client.h"

#include <deque>
#include <future>
#include <memory>
#include <utility>

#include <nlohmann/json.hpp>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "common/thread_pool.h"
#include "proto/grpc_util.h"

namespace lrod::client {
namespace {

using EncodedFrame = absl::StatusOr<v1::FrameData>;

// A frame on its way to the call: compressing on the pool, or already encoded.
struct PendingFrame {
  std::string source;
  bool with_images = false;
  std::future<EncodedFrame> data;
};

std::string SourceOf(const Frame& frame) {
  return frame.source.empty() ? absl::StrCat("frame ", frame.index) : frame.source;
}

// Errors about a frame start with where it came from, once.
absl::Status NameFrame(const absl::Status& status, const std::string& source) {
  if (absl::StrContains(status.message(), source)) return status;
  return absl::Status(status.code(), absl::StrCat(source, ": ", status.message()));
}

}  // namespace

bool IsValidStreamName(const std::string& name) {
  if (name.empty() || name.size() > 64) return false;
  for (char c : name) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '.' || c == '-';
    if (!ok) return false;
  }
  return true;
}

absl::Status IngestClientOptions::Validate() const {
  if (!IsValidStreamName(stream)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "stream must be 1 to 64 characters of A-Z a-z 0-9 _ . -, got '", stream, "'"));
  }
  if (auto s = motion.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("motion: ", s.message()));
  }
  if (auto s = encode.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("encode: ", s.message()));
  }
  if (encode_threads < 1 || encode_threads > 256) {
    return absl::InvalidArgumentError(
        absl::StrCat("encode_threads must be 1 to 256, got ", encode_threads));
  }
  if (max_frames_in_flight < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_frames_in_flight must be >= 0, got ", max_frames_in_flight));
  }
  return absl::OkStatus();
}

absl::StatusOr<v1::IngestReply> IngestDataset(
    v1::Coordinator::StubInterface& stub, Dataset& dataset, const IngestClientOptions& options,
    const std::function<void(const IngestProgress&)>& progress) {
  grpc::ClientContext context;
  context.set_wait_for_ready(true);
  return IngestDataset(stub, context, dataset, options, progress);
}

absl::StatusOr<v1::IngestReply> IngestDataset(
    v1::Coordinator::StubInterface& stub, grpc::ClientContext& context, Dataset& dataset,
    const IngestClientOptions& options,
    const std::function<void(const IngestProgress&)>& progress) {
  LROD_RETURN_IF_ERROR(options.Validate());
  LROD_ASSIGN_OR_RETURN(discovery::MotionSequencer sequencer,
                        discovery::MotionSequencer::Create(options.motion));
  // Whether the local sequencer still mirrors the coordinator's: it does while every frame so
  // far had a pose (a frame without one gets its pose from the coordinator's odometry).
  bool mirroring = options.prefilter;

  v1::IngestRequest header_request;
  v1::IngestHeader* header = header_request.mutable_header();
  header->set_stream(options.stream);
  wire::ToProto(dataset.intrinsics(), header->mutable_intrinsics());
  header->set_dataset(dataset.description());
  header->set_motion_options_json(nlohmann::json(options.motion).dump());

  v1::IngestReply reply;
  std::unique_ptr<grpc::ClientWriterInterface<v1::IngestRequest>> writer =
      stub.Ingest(&context, &reply);

  // Θmotion on the metadata, before the reader decodes the images.
  struct Verdict {
    uint64_t index = 0;
    bool kept = false;
  };
  std::optional<Verdict> decided;
  absl::Status filter_error;
  dataset.set_image_filter([&](const Frame& metadata) {
    if (!mirroring) return true;
    if (!metadata.pose.has_value()) {
      mirroring = false;
      return true;
    }
    absl::StatusOr<discovery::MotionSequencer::Decision> d =
        sequencer.Push(metadata.timestamp, *metadata.pose);
    if (!d.ok()) {
      filter_error = NameFrame(absl::InvalidArgumentError(d.status().message()), SourceOf(metadata));
      return false;
    }
    decided = Verdict{metadata.index, d->kept};
    return d->kept;
  });
  absl::Cleanup clear_filter = [&dataset] { dataset.set_image_filter(nullptr); };

  IngestProgress report;
  report.frames_total = dataset.size_hint();
  const size_t max_in_flight = options.max_frames_in_flight > 0
                                   ? static_cast<size_t>(options.max_frames_in_flight)
                                   : 2 * static_cast<size_t>(options.encode_threads);
  bool write_failed = false;  // the coordinator ended the call: its status says why
  absl::Status local_error;   // the encoder failed on a frame: nothing after it is sent
  absl::Status read_error;    // the dataset or Θmotion failed on a frame: what came before is sent

  std::deque<PendingFrame> pending;
  // Declared after what its tasks use, so it drains before they go away.
  ThreadPool pool(static_cast<unsigned>(options.encode_threads));

  // Sends the oldest pending frame once it is encoded: frames go out strictly in order.
  auto send_oldest = [&]() {
    PendingFrame next = std::move(pending.front());
    pending.pop_front();
    EncodedFrame data = next.data.get();
    if (!data.ok()) {
      local_error = NameFrame(data.status(), next.source);
      return;
    }
    v1::IngestRequest request;
    *request.mutable_frame() = std::move(*data);
    if (!writer->Write(request)) {
      write_failed = true;
      return;
    }
    ++report.frames_sent;
    if (next.with_images) ++report.frames_with_images;
    if (progress) progress(report);
  };

  if (!writer->Write(header_request)) write_failed = true;
  while (!write_failed && local_error.ok()) {
    while (pending.size() >= max_in_flight && !write_failed && local_error.ok()) send_oldest();
    if (write_failed || !local_error.ok()) break;

    absl::StatusOr<std::optional<Frame>> next = dataset.Next();
    if (!filter_error.ok()) {
      read_error = filter_error;
      break;
    }
    if (!next.ok()) {
      read_error = next.status();
      break;
    }
    if (!next->has_value()) break;
    Frame frame = std::move(**next);
    ++report.frames_read;

    bool with_images = true;
    if (decided.has_value() && decided->index == frame.index) {
      with_images = decided->kept;
    } else if (mirroring) {
      // A reader that decodes every frame never asks the filter: decide here, still before
      // anything is encoded.
      if (!frame.pose.has_value()) {
        mirroring = false;
      } else {
        absl::StatusOr<discovery::MotionSequencer::Decision> d =
            sequencer.Push(frame.timestamp, *frame.pose);
        if (!d.ok()) {
          read_error = NameFrame(absl::InvalidArgumentError(d.status().message()), SourceOf(frame));
          break;
        }
        with_images = d->kept;
      }
    }
    decided.reset();

    PendingFrame item;
    item.source = SourceOf(frame);
    item.with_images = with_images;
    if (with_images) {
      auto shared = std::make_shared<Frame>(std::move(frame));
      item.data = pool.Submit([shared, &options]() -> EncodedFrame {
        return wire::EncodeFrame(*shared, options.encode, /*with_images=*/true);
      });
    } else {
      // Index, timestamp and pose only: nothing to compress.
      std::promise<EncodedFrame> ready;
      ready.set_value(wire::EncodeFrame(frame, options.encode, /*with_images=*/false));
      item.data = ready.get_future();
    }
    pending.push_back(std::move(item));
  }
  // Everything still pending came before the frame that failed to read, if one did.
  while (!pending.empty() && !write_failed && local_error.ok()) send_oldest();
  if (local_error.ok()) local_error = read_error;

  if (write_failed) {
    // The coordinator refused something or went away; its status names the frame.
    const absl::Status server = wire::FromGrpc(writer->Finish());
    if (!server.ok()) return server;
    return absl::UnavailableError(absl::StrCat("the coordinator closed the ingest of stream ",
                                               options.stream, " after ", report.frames_sent,
                                               " frames"));
  }
  // What was sent before a local error is committed too, but the stream is not complete: say
  // so, so that its open sequence stays open and jobs following it keep waiting.
  if (!local_error.ok()) {
    v1::IngestRequest abandon;
    abandon.set_abandon(true);
    (void)writer->Write(abandon);
  }
  writer->WritesDone();
  const absl::Status server = wire::FromGrpc(writer->Finish());
  if (!local_error.ok()) {
    if (server.ok()) return local_error;
    return absl::Status(local_error.code(),
                        absl::StrCat(local_error.message(), " (and the coordinator answered: ",
                                     server.message(), ")"));
  }
  if (!server.ok()) return server;
  return reply;
}

}  // namespace lrod::client
