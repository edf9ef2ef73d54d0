#pragma once
// Θmotion and Θseq over the frame stream (paper §VI-B). The coordinator pushes every frame's
// camera-to-world pose as it is ingested; the sequencer says whether the frame is kept (the
// camera moved more than gamma_min since the last KEPT frame) and which sequence it belongs to
// (a new one after a jump larger than gamma_max, after m kept frames, or after a pause in time).
// The verdicts become Candidate::frame_kept and Candidate::sequence_id, which the `motion` and
// `seq` constraints read (constraints/sequencing.h).
//
// Motion magnitude. The paper writes M(T) = ||T||_F. Read literally, the identity (no motion)
// would have M = 2, so we use M(T) = ||T - I||_F of the 4x4 homogeneous relative pose:
//   M(T)^2 = ||R - I||_F^2 + ||t||^2 = 8 sin^2(theta / 2) + ||t||^2,
// with theta the rotation angle. Pure translation by d metres gives M = d; pure rotation gives
// M = 2 sqrt(2) sin(theta / 2), about sqrt(2) pi / 180 = 0.0247 per degree for small angles.
// T is the pose of the current camera in the frame of the last kept camera,
// T = P_kept^-1 P_current, so M does not depend on the world frame.
//
// Calibration of the defaults (paper: "γmin and γmax are calibrated so that we capture m data
// samples in 20 seconds moving in a straight line at HERB's slowest and fastest speed"). Our
// robot drives at 0.2 to 0.6 m/s and the camera runs at 22 fps. Capturing m = 50 samples in
// 20 s at speed v means one sample every v * 20 s / 50 of travel, and on a straight line that
// travel is M. We take gamma_min from the slowest and gamma_max from the fastest speed:
//   gamma_min = 0.2 m/s * 20 s / 50 = 0.08    (≈ 3.24° of rotation in place)
//   gamma_max = 0.6 m/s * 20 s / 50 = 0.24    (≈ 9.74° of rotation in place)
// What the filter then does at 22 fps (per-frame travel 0.2/22 = 9.09 mm and 0.6/22 = 27.3 mm):
//  - 0.2 m/s: kept once 9 frames have passed (9 x 9.09 mm = 81.8 mm > 80 mm, 8 frames = 72.7 mm
//    is not), i.e. every 0.409 s: 49 samples in the first 20 s (frames 0, 9, ..., 432 of
//    0..439), the 50th at frame 441; a sequence of m = 50 spans 20.05 s.
//  - 0.6 m/s: kept every 3rd frame (81.8 mm), every 0.136 s: a sequence of 50 spans 6.7 s.
//  - The motion between two kept frames is normally in (gamma_min, gamma_min + one frame of
//    travel] ⊂ (0.08, 0.108] at these speeds, so M > gamma_max = 0.24 between kept frames
//    means the camera moved more than 8 frames of driving at top speed would take it: a jump
//    (dropped frames, relocalisation, a teleported pose), and the world frame of the new part
//    cannot be trusted to line up with the old one, so a new sequence starts.
// Pauses: a robot standing still keeps nothing. If more than max_time_gap_s passed since the
// last kept frame, the next kept frame starts a new sequence: the scene may have changed, which
// breaks Θstatic's assumption inside a sequence. Default 20 s, the span of one full sequence at
// the slowest speed.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace lrod::discovery {

struct MotionFilterOptions {
  // Θmotion: a frame is kept when M(T) to the last kept frame exceeds this. Default 0.08
  // (metres of translation; see the calibration above). Must be finite and >= 0.
  double gamma_min = 0.08;
  // Θseq: a kept frame with M(T) above this starts a new sequence (a jump). Default 0.24. Must be
  // finite and > gamma_min.
  double gamma_max = 0.24;
  // Θseq: at most this many kept frames per sequence (the paper's m). Default 50. Must be >= 1.
  int max_sequence_length = 50;
  // Θseq: a kept frame more than this many seconds after the previous kept frame starts a new
  // sequence. Default 20 s. 0 disables the rule. Must be finite and >= 0.
  double max_time_gap_s = 20.0;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const MotionFilterOptions& o);
void from_json(const nlohmann::json& j, MotionFilterOptions& o);

// M(T) = ||T - I||_F of a rigid transform (see above).
double MotionMagnitude(const Eigen::Isometry3d& relative);

// Why a kept frame opened a new sequence.
enum class SequenceBreak {
  kNone,       // the frame continues the current sequence (or was not kept)
  kFirst,      // first frame of the stream
  kRequested,  // StartNewSequence() was called (e.g. odometry lost track)
  kJump,       // M(T) > gamma_max
  kTimeGap,    // more than max_time_gap_s since the last kept frame
  kLength,     // the previous sequence had max_sequence_length kept frames
};
std::string SequenceBreakName(SequenceBreak reason);

// Streaming Θmotion and Θseq: O(1) state (the last kept pose and time, counters), no allocation
// per frame. Deterministic: the decisions depend only on the pushed values.
class MotionSequencer {
 public:
  struct Decision {
    bool kept = false;         // Θmotion: the frame is kept
    uint64_t sequence_id = 0;  // Θseq: sequence of the frame (of the last kept one if not kept)
    double motion = 0.0;       // M(T) to the last kept frame; 0 before any frame was kept
    SequenceBreak new_sequence = SequenceBreak::kNone;  // set when this frame opened a sequence
    bool operator==(const Decision&) const = default;
  };

  static absl::StatusOr<MotionSequencer> Create(const MotionFilterOptions& options);

  // Everything the decisions depend on, so a sequencer can be stored and resumed (the
  // coordinator persists it with every batch of ingested frames): a restored sequencer decides
  // the next frames exactly as the original would have.
  struct State {
    uint64_t frames_pushed = 0;
    uint64_t frames_kept = 0;
    double last_timestamp = 0.0;
    Eigen::Isometry3d last_kept_pose = Eigen::Isometry3d::Identity();
    double last_kept_timestamp = 0.0;
    uint64_t sequence_id = 0;
    int kept_in_sequence = 0;
    bool break_requested = false;
  };
  State state() const;
  // INVALID_ARGUMENT for invalid options or a state no sequencer could have been in.
  static absl::StatusOr<MotionSequencer> Restore(const MotionFilterOptions& options,
                                                 const State& state);

  // Decides for the next frame of the stream. Errors (InvalidArgument, nothing changes): a
  // timestamp that is not finite or earlier than the previous one; a pose that is not finite or
  // whose rotation is not orthonormal with determinant 1 (tolerance 1e-4).
  absl::StatusOr<Decision> Push(double timestamp, const Eigen::Isometry3d& pose);

  // The next pushed frame is kept whatever its motion and opens a new sequence, as the first
  // frame of a stream does. For a break in the poses, e.g. when visual odometry lost track and
  // its chain of poses no longer lines up with the earlier frames.
  void StartNewSequence() { break_requested_ = true; }

  const MotionFilterOptions& options() const { return options_; }
  uint64_t frames_pushed() const { return frames_pushed_; }
  uint64_t frames_kept() const { return frames_kept_; }

 private:
  explicit MotionSequencer(const MotionFilterOptions& options) : options_(options) {}

  MotionFilterOptions options_;
  uint64_t frames_pushed_ = 0;
  uint64_t frames_kept_ = 0;
  double last_timestamp_ = 0.0;
  Eigen::Isometry3d last_kept_pose_ = Eigen::Isometry3d::Identity();
  double last_kept_timestamp_ = 0.0;
  uint64_t sequence_id_ = 0;
  int kept_in_sequence_ = 0;
  bool break_requested_ = false;
};

// The sequencer over a whole trajectory: timestamps[i] and poses[i] are frame i. Errors: the
// options are invalid, the spans differ in length, or a frame is invalid (the message names its
// index).
absl::StatusOr<std::vector<MotionSequencer::Decision>> SequenceTrajectory(
    std::span<const double> timestamps, std::span<const Eigen::Isometry3d> poses,
    const MotionFilterOptions& options);

}  // namespace lrod::discovery
