#include "discovery/motion_filter.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "common/status_macros.h"

namespace lrod::discovery {

absl::Status MotionFilterOptions::Validate() const {
  if (!(std::isfinite(gamma_min) && gamma_min >= 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("motion.gamma_min must be finite and >= 0, got ", gamma_min));
  }
  if (!(std::isfinite(gamma_max) && gamma_max > gamma_min)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "motion.gamma_max must be finite and > gamma_min (", gamma_min, "), got ", gamma_max));
  }
  if (max_sequence_length < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("motion.max_sequence_length must be >= 1, got ", max_sequence_length));
  }
  if (!(std::isfinite(max_time_gap_s) && max_time_gap_s >= 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("motion.max_time_gap_s must be finite and >= 0, got ", max_time_gap_s));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const MotionFilterOptions& o) {
  j = {{"gamma_min", o.gamma_min},
       {"gamma_max", o.gamma_max},
       {"max_sequence_length", o.max_sequence_length},
       {"max_time_gap_s", o.max_time_gap_s}};
}

void from_json(const nlohmann::json& j, MotionFilterOptions& o) {
  o.gamma_min = j.value("gamma_min", o.gamma_min);
  o.gamma_max = j.value("gamma_max", o.gamma_max);
  o.max_sequence_length = j.value("max_sequence_length", o.max_sequence_length);
  o.max_time_gap_s = j.value("max_time_gap_s", o.max_time_gap_s);
}

double MotionMagnitude(const Eigen::Isometry3d& relative) {
  // From the linear part and the translation: the stored bottom row plays no part.
  const double rotation = (relative.linear() - Eigen::Matrix3d::Identity()).squaredNorm();
  return std::sqrt(rotation + relative.translation().squaredNorm());
}

std::string SequenceBreakName(SequenceBreak reason) {
  switch (reason) {
    case SequenceBreak::kNone: return "none";
    case SequenceBreak::kFirst: return "first";
    case SequenceBreak::kRequested: return "requested";
    case SequenceBreak::kJump: return "jump";
    case SequenceBreak::kTimeGap: return "time_gap";
    case SequenceBreak::kLength: return "length";
  }
  return "unknown";
}

absl::StatusOr<MotionSequencer> MotionSequencer::Create(const MotionFilterOptions& options) {
  LROD_RETURN_IF_ERROR(options.Validate());
  return MotionSequencer(options);
}

MotionSequencer::State MotionSequencer::state() const {
  State s;
  s.frames_pushed = frames_pushed_;
  s.frames_kept = frames_kept_;
  s.last_timestamp = last_timestamp_;
  s.last_kept_pose = last_kept_pose_;
  s.last_kept_timestamp = last_kept_timestamp_;
  s.sequence_id = sequence_id_;
  s.kept_in_sequence = kept_in_sequence_;
  s.break_requested = break_requested_;
  return s;
}

absl::StatusOr<MotionSequencer> MotionSequencer::Restore(const MotionFilterOptions& options,
                                                         const State& state) {
  LROD_RETURN_IF_ERROR(options.Validate());
  if (state.frames_kept > state.frames_pushed || state.kept_in_sequence < 0 ||
      state.kept_in_sequence > options.max_sequence_length ||
      !std::isfinite(state.last_timestamp) || !std::isfinite(state.last_kept_timestamp) ||
      !state.last_kept_pose.matrix().allFinite()) {
    return absl::InvalidArgumentError("sequencer state is inconsistent");
  }
  MotionSequencer s(options);
  s.frames_pushed_ = state.frames_pushed;
  s.frames_kept_ = state.frames_kept;
  s.last_timestamp_ = state.last_timestamp;
  s.last_kept_pose_ = state.last_kept_pose;
  s.last_kept_timestamp_ = state.last_kept_timestamp;
  s.sequence_id_ = state.sequence_id;
  s.kept_in_sequence_ = state.kept_in_sequence;
  s.break_requested_ = state.break_requested;
  return s;
}

namespace {

absl::Status CheckPose(double timestamp, const Eigen::Isometry3d& pose) {
  if (!pose.linear().allFinite() || !pose.translation().allFinite()) {
    return absl::InvalidArgumentError(
        absl::StrCat("pose at t=", timestamp, " has a non-finite entry"));
  }
  const Eigen::Matrix3d& r = pose.linear();
  const double orthonormality = (r.transpose() * r - Eigen::Matrix3d::Identity()).norm();
  if (orthonormality > 1e-4 || std::abs(r.determinant() - 1.0) > 1e-4) {
    return absl::InvalidArgumentError(
        absl::StrCat("pose at t=", timestamp, " is not a rigid transform (|R^T R - I| = ",
                     orthonormality, ", det R = ", r.determinant(), ")"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<MotionSequencer::Decision> MotionSequencer::Push(double timestamp,
                                                                const Eigen::Isometry3d& pose) {
  if (!std::isfinite(timestamp)) {
    return absl::InvalidArgumentError(absl::StrCat("frame timestamp ", timestamp,
                                                   " is not finite"));
  }
  if (frames_pushed_ > 0 && timestamp < last_timestamp_) {
    return absl::InvalidArgumentError(absl::StrCat("frame timestamp ", timestamp,
                                                   " is earlier than the previous frame's ",
                                                   last_timestamp_));
  }
  LROD_RETURN_IF_ERROR(CheckPose(timestamp, pose));

  Decision d;
  const bool restart = frames_kept_ == 0 || break_requested_;
  if (frames_kept_ > 0) d.motion = MotionMagnitude(last_kept_pose_.inverse() * pose);
  d.kept = restart || d.motion > options_.gamma_min;

  if (d.kept) {
    if (frames_kept_ == 0) {
      d.new_sequence = SequenceBreak::kFirst;
    } else if (break_requested_) {
      d.new_sequence = SequenceBreak::kRequested;
    } else if (d.motion > options_.gamma_max) {
      d.new_sequence = SequenceBreak::kJump;
    } else if (options_.max_time_gap_s > 0.0 &&
               timestamp - last_kept_timestamp_ > options_.max_time_gap_s) {
      d.new_sequence = SequenceBreak::kTimeGap;
    } else if (kept_in_sequence_ >= options_.max_sequence_length) {
      d.new_sequence = SequenceBreak::kLength;
    }
    if (d.new_sequence != SequenceBreak::kNone) {
      if (frames_kept_ > 0) ++sequence_id_;
      kept_in_sequence_ = 0;
    }
    ++kept_in_sequence_;
    ++frames_kept_;
    last_kept_pose_ = pose;
    last_kept_timestamp_ = timestamp;
    break_requested_ = false;
  }
  d.sequence_id = sequence_id_;
  ++frames_pushed_;
  last_timestamp_ = timestamp;
  return d;
}

absl::StatusOr<std::vector<MotionSequencer::Decision>> SequenceTrajectory(
    std::span<const double> timestamps, std::span<const Eigen::Isometry3d> poses,
    const MotionFilterOptions& options) {
  if (timestamps.size() != poses.size()) {
    return absl::InvalidArgumentError(absl::StrCat(timestamps.size(), " timestamps but ",
                                                   poses.size(), " poses"));
  }
  LROD_ASSIGN_OR_RETURN(MotionSequencer sequencer, MotionSequencer::Create(options));
  std::vector<MotionSequencer::Decision> decisions;
  decisions.reserve(poses.size());
  for (size_t i = 0; i < poses.size(); ++i) {
    absl::StatusOr<MotionSequencer::Decision> d = sequencer.Push(timestamps[i], poses[i]);
    if (!d.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("frame ", i, ": ", std::string(d.status().message())));
    }
    decisions.push_back(*d);
  }
  return decisions;
}

}  // namespace lrod::discovery
