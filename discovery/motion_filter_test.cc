#include "discovery/motion_filter.h"

#include <cmath>
#include <numbers>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace lrod::discovery {
namespace {

using Decision = MotionSequencer::Decision;
using ::testing::HasSubstr;

constexpr double kFps = 22.0;

double Deg(double degrees) { return degrees * std::numbers::pi / 180.0; }

Eigen::Isometry3d Translation(double x, double y = 0.0, double z = 0.0) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(x, y, z);
  return t;
}

Eigen::Isometry3d Yaw(double radians) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(radians, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return t;
}

struct Stream {
  std::vector<double> timestamps;
  std::vector<Eigen::Isometry3d> poses;
};

// A straight line along the camera's z axis at `speed` m/s, sampled at 22 fps.
Stream StraightLine(double speed, int frames) {
  Stream s;
  for (int i = 0; i < frames; ++i) {
    s.timestamps.push_back(i / kFps);
    s.poses.push_back(Translation(0.0, 0.0, speed * i / kFps));
  }
  return s;
}

std::vector<Decision> Sequence(const Stream& s, const MotionFilterOptions& options = {}) {
  absl::StatusOr<std::vector<Decision>> d = SequenceTrajectory(s.timestamps, s.poses, options);
  EXPECT_TRUE(d.ok()) << d.status();
  return d.ok() ? *d : std::vector<Decision>{};
}

std::vector<int> KeptFrames(const std::vector<Decision>& decisions) {
  std::vector<int> kept;
  for (size_t i = 0; i < decisions.size(); ++i) {
    if (decisions[i].kept) kept.push_back(static_cast<int>(i));
  }
  return kept;
}

// Frame indices that opened a sequence.
std::vector<int> SequenceStarts(const std::vector<Decision>& decisions) {
  std::vector<int> starts;
  for (size_t i = 0; i < decisions.size(); ++i) {
    if (decisions[i].new_sequence != SequenceBreak::kNone) starts.push_back(static_cast<int>(i));
  }
  return starts;
}

std::vector<int> EveryKth(int k, int frames) {
  std::vector<int> v;
  for (int i = 0; i < frames; i += k) v.push_back(i);
  return v;
}

TEST(MotionMagnitude, IsFrobeniusNormOfTMinusIdentity) {
  EXPECT_EQ(MotionMagnitude(Eigen::Isometry3d::Identity()), 0.0);
  EXPECT_NEAR(MotionMagnitude(Translation(0.3, 0.4)), 0.5, 1e-15);
  // ||R - I||_F = 2 sqrt(2) sin(theta / 2) for a rotation by theta about any axis.
  Eigen::Isometry3d r = Eigen::Isometry3d::Identity();
  r.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  EXPECT_NEAR(MotionMagnitude(r), 2.0 * std::sqrt(2.0) * std::sin(0.35), 1e-12);
  Eigen::Isometry3d both = r;
  both.translation() = Eigen::Vector3d(0.0, 0.0, 0.2);
  EXPECT_NEAR(MotionMagnitude(both), std::hypot(2.0 * std::sqrt(2.0) * std::sin(0.35), 0.2),
              1e-12);
  // The default thresholds as rotations in place: 3.24 and 9.74 degrees.
  EXPECT_NEAR(2.0 * std::asin(0.08 / (2.0 * std::sqrt(2.0))), Deg(3.2416), 1e-5);
  EXPECT_NEAR(2.0 * std::asin(0.24 / (2.0 * std::sqrt(2.0))), Deg(9.7351), 1e-5);
}

TEST(MotionSequencer, SlowestSpeedKeepsFortyNineFramesInTwentySeconds) {
  // 0.2 m/s at 22 fps = 9.09 mm per frame; 9 frames (81.8 mm) exceed gamma_min = 0.08, 8 frames
  // (72.7 mm) do not. Frames 0..439 are the first 20 s: kept 0, 9, ..., 432 = 49 frames.
  const std::vector<Decision> d = Sequence(StraightLine(0.2, 440));
  EXPECT_EQ(KeptFrames(d), EveryKth(9, 440));
  EXPECT_EQ(SequenceStarts(d), std::vector<int>{0});
  EXPECT_EQ(d[0].new_sequence, SequenceBreak::kFirst);
  EXPECT_NEAR(d[9].motion, 9 * 0.2 / kFps, 1e-12);
  EXPECT_NEAR(d[8].motion, 8 * 0.2 / kFps, 1e-12);
  for (const Decision& x : d) EXPECT_EQ(x.sequence_id, 0u);
}

TEST(MotionSequencer, SlowestSpeedSequencesOfFiftySpanTwentySeconds) {
  // 60 s at 0.2 m/s: kept 0, 9, ..., 1314 (147 frames). Sequences of m = 50 kept frames start
  // at kept frames 0, 50, 100 = frames 0, 450, 900 (450 frames = 20.45 s apart).
  const std::vector<Decision> d = Sequence(StraightLine(0.2, 1320));
  EXPECT_EQ(KeptFrames(d), EveryKth(9, 1320));
  EXPECT_EQ(SequenceStarts(d), (std::vector<int>{0, 450, 900}));
  EXPECT_EQ(d[450].new_sequence, SequenceBreak::kLength);
  EXPECT_EQ(d[450].sequence_id, 1u);
  EXPECT_EQ(d[449].sequence_id, 0u);  // not kept: reports the current sequence
  EXPECT_EQ(d[1314].sequence_id, 2u);
}

TEST(MotionSequencer, FastestSpeedKeepsEveryThirdFrame) {
  // 0.6 m/s at 22 fps = 27.3 mm per frame: 3 frames = 81.8 mm > 0.08 > 2 frames = 54.5 mm.
  // 20 s = frames 0..439: kept 0, 3, ..., 438 (147), sequences at kept 0, 50, 100 = frames 0,
  // 150, 300, holding 50, 50 and 47 kept frames.
  const std::vector<Decision> d = Sequence(StraightLine(0.6, 440));
  EXPECT_EQ(KeptFrames(d), EveryKth(3, 440));
  EXPECT_EQ(SequenceStarts(d), (std::vector<int>{0, 150, 300}));
  EXPECT_EQ(d[438].sequence_id, 2u);
}

TEST(MotionSequencer, StandingStillKeepsOnlyTheFirstFrame) {
  Stream s;
  for (int i = 0; i < 200; ++i) {
    s.timestamps.push_back(i / kFps);
    s.poses.push_back(Translation(1.0, 2.0, 3.0) * Yaw(0.5));
  }
  const std::vector<Decision> d = Sequence(s);
  EXPECT_EQ(KeptFrames(d), std::vector<int>{0});
  for (size_t i = 1; i < d.size(); ++i) EXPECT_NEAR(d[i].motion, 0.0, 1e-15);
}

TEST(MotionSequencer, RotationInPlaceIsMotion) {
  // 30 deg/s at 22 fps = 1.364 deg per frame. gamma_min = 0.08 is 3.24 deg: 3 frames (4.09 deg,
  // M = 0.1009) pass, 2 frames (2.73 deg, M = 0.0673) do not. 440 frames: 147 kept.
  Stream s;
  for (int i = 0; i < 440; ++i) {
    s.timestamps.push_back(i / kFps);
    s.poses.push_back(Translation(0.5, 0.0, 0.5) * Yaw(Deg(30.0) * i / kFps));
  }
  const std::vector<Decision> d = Sequence(s);
  EXPECT_EQ(KeptFrames(d), EveryKth(3, 440));
  EXPECT_NEAR(d[3].motion, 2.0 * std::sqrt(2.0) * std::sin(Deg(3 * 30.0 / kFps) / 2), 1e-12);
}

TEST(MotionSequencer, JumpAboveGammaMaxStartsANewSequence) {
  // 0.2 m/s; at frame 100 the pose jumps 0.3 m forward. Frame 99 = 11 x 9 was kept; frame 100
  // is 0.3 + 9.09 mm = 0.309 > gamma_max = 0.24 away: kept, new sequence. Then kept every 9th
  // again: 109, 118, ...
  Stream s = StraightLine(0.2, 200);
  for (int i = 100; i < 200; ++i) s.poses[i] = Translation(0.0, 0.0, 0.3) * s.poses[i];
  const std::vector<Decision> d = Sequence(s);
  EXPECT_EQ(SequenceStarts(d), (std::vector<int>{0, 100}));
  EXPECT_EQ(d[100].new_sequence, SequenceBreak::kJump);
  EXPECT_NEAR(d[100].motion, 0.3 + 0.2 / kFps, 1e-12);
  EXPECT_EQ(d[100].sequence_id, 1u);
  EXPECT_FALSE(d[101].kept);
  EXPECT_TRUE(d[109].kept);
  EXPECT_EQ(d[109].sequence_id, 1u);

  // A jump in rotation: 20 degrees at once, M = 2 sqrt(2) sin(10 deg) = 0.491.
  Stream r = StraightLine(0.0, 10);
  for (int i = 5; i < 10; ++i) r.poses[i] = Yaw(Deg(20.0));
  const std::vector<Decision> dr = Sequence(r);
  EXPECT_EQ(KeptFrames(dr), (std::vector<int>{0, 5}));
  EXPECT_EQ(dr[5].new_sequence, SequenceBreak::kJump);
}

TEST(MotionSequencer, MaxSequenceLengthStartsANewSequence) {
  MotionFilterOptions options;
  options.max_sequence_length = 3;
  // 0.6 m/s: kept frames 0, 3, 6, ...; sequences of 3 start at kept 0, 3, 6 = frames 0, 9, 18.
  const std::vector<Decision> d = Sequence(StraightLine(0.6, 27), options);
  EXPECT_EQ(SequenceStarts(d), (std::vector<int>{0, 9, 18}));
  EXPECT_EQ(d[9].new_sequence, SequenceBreak::kLength);
  EXPECT_EQ(d[3].sequence_id, 0u);
  EXPECT_EQ(d[6].sequence_id, 0u);
  EXPECT_EQ(d[12].sequence_id, 1u);
  EXPECT_EQ(d[24].sequence_id, 2u);
}

TEST(MotionSequencer, PauseLongerThanMaxTimeGapStartsANewSequence) {
  // Drive 1 s at 0.2 m/s, stand still 25 s, drive on. The first kept frame after the pause is
  // 25+ s after the previous kept one (> 20 s): a new sequence, and only because of the time.
  Stream s;
  double z = 0.0;
  for (int i = 0; i < 22 * 30; ++i) {
    const double t = i / kFps;
    const bool moving = t < 1.0 || t >= 26.0;
    if (moving && i > 0) z += 0.2 / kFps;
    s.timestamps.push_back(t);
    s.poses.push_back(Translation(0.0, 0.0, z));
  }
  const std::vector<Decision> d = Sequence(s);
  const std::vector<int> starts = SequenceStarts(d);
  ASSERT_EQ(starts.size(), 2u);
  EXPECT_EQ(d[starts[1]].new_sequence, SequenceBreak::kTimeGap);
  EXPECT_GE(s.timestamps[starts[1]], 26.0);
  EXPECT_LT(d[starts[1]].motion, 0.24);

  MotionFilterOptions no_gap;
  no_gap.max_time_gap_s = 0.0;
  EXPECT_EQ(SequenceStarts(Sequence(s, no_gap)), std::vector<int>{0});
}

TEST(MotionSequencer, StartNewSequenceKeepsTheNextFrame) {
  absl::StatusOr<MotionSequencer> seq = MotionSequencer::Create({});
  ASSERT_TRUE(seq.ok());
  const Eigen::Isometry3d still = Translation(1.0);
  EXPECT_TRUE(seq->Push(0.0, still)->kept);
  EXPECT_FALSE(seq->Push(0.1, still)->kept);
  seq->StartNewSequence();
  const Decision d = *seq->Push(0.2, still);
  EXPECT_TRUE(d.kept);
  EXPECT_EQ(d.new_sequence, SequenceBreak::kRequested);
  EXPECT_EQ(d.sequence_id, 1u);
  EXPECT_FALSE(seq->Push(0.3, still)->kept);  // one frame only
  EXPECT_EQ(seq->frames_pushed(), 4u);
  EXPECT_EQ(seq->frames_kept(), 2u);
}

TEST(MotionSequencer, RejectsBadFramesAndKeepsItsState) {
  absl::StatusOr<MotionSequencer> seq = MotionSequencer::Create({});
  ASSERT_TRUE(seq.ok());
  ASSERT_TRUE(seq->Push(1.0, Eigen::Isometry3d::Identity()).ok());
  EXPECT_THAT(std::string(seq->Push(0.5, Translation(1.0)).status().message()),
              HasSubstr("earlier than the previous frame's 1"));
  EXPECT_EQ(seq->Push(std::nan(""), Translation(1.0)).status().code(),
            absl::StatusCode::kInvalidArgument);
  Eigen::Isometry3d scaled = Eigen::Isometry3d::Identity();
  scaled.linear() *= 2.0;
  EXPECT_THAT(std::string(seq->Push(2.0, scaled).status().message()),
              HasSubstr("not a rigid transform"));
  EXPECT_THAT(std::string(seq->Push(2.0, Translation(std::nan(""))).status().message()),
              HasSubstr("non-finite"));
  EXPECT_EQ(seq->frames_pushed(), 1u);
  const Decision d = *seq->Push(2.0, Translation(0.1));
  EXPECT_TRUE(d.kept);
  EXPECT_NEAR(d.motion, 0.1, 1e-15);
  EXPECT_EQ(d.sequence_id, 0u);
}

TEST(MotionSequencer, DecisionsDoNotDependOnTheWorldFrame) {
  Stream s;
  for (int i = 0; i < 300; ++i) {
    s.timestamps.push_back(i / kFps);
    s.poses.push_back(Translation(0.3 * std::sin(i / 40.0), 0.0, 0.4 * i / kFps) *
                      Yaw(Deg(20.0) * std::sin(i / 25.0)));
  }
  Stream moved = s;
  Eigen::Isometry3d world = Translation(5.0, -2.0, 7.0);
  world.linear() = Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.2, 1, 0.3).normalized()).matrix();
  for (Eigen::Isometry3d& p : moved.poses) p = world * p;
  const std::vector<Decision> a = Sequence(s), b = Sequence(moved);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(KeptFrames(a), KeptFrames(b));
  EXPECT_EQ(SequenceStarts(a), SequenceStarts(b));
  EXPECT_GT(KeptFrames(a).size(), 20u);
}

TEST(SequenceTrajectory, MatchesStreamingAndNamesTheBadFrame) {
  const Stream s = StraightLine(0.6, 100);
  absl::StatusOr<MotionSequencer> seq = MotionSequencer::Create({});
  ASSERT_TRUE(seq.ok());
  std::vector<Decision> streamed;
  for (size_t i = 0; i < s.poses.size(); ++i) {
    streamed.push_back(*seq->Push(s.timestamps[i], s.poses[i]));
  }
  EXPECT_EQ(Sequence(s), streamed);

  Stream bad = s;
  bad.timestamps[42] = bad.timestamps[41] - 1.0;
  EXPECT_THAT(std::string(SequenceTrajectory(bad.timestamps, bad.poses, {}).status().message()),
              HasSubstr("frame 42: frame timestamp"));
  bad.timestamps.pop_back();
  EXPECT_THAT(std::string(SequenceTrajectory(bad.timestamps, bad.poses, {}).status().message()),
              HasSubstr("99 timestamps but 100 poses"));
}

TEST(MotionFilterOptions, ValidateNamesTheFieldAndJsonRoundTrips) {
  MotionFilterOptions o;
  EXPECT_TRUE(o.Validate().ok());
  o.gamma_max = 0.05;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("motion.gamma_max"));
  o = MotionFilterOptions();
  o.gamma_min = -1;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("motion.gamma_min"));
  o = MotionFilterOptions();
  o.max_sequence_length = 0;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("motion.max_sequence_length"));
  o = MotionFilterOptions();
  o.max_time_gap_s = -1;
  EXPECT_THAT(std::string(o.Validate().message()), HasSubstr("motion.max_time_gap_s"));
  EXPECT_FALSE(MotionSequencer::Create(o).ok());

  o = MotionFilterOptions();
  o.gamma_min = 0.05;
  o.gamma_max = 0.5;
  o.max_sequence_length = 30;
  o.max_time_gap_s = 3.5;
  const MotionFilterOptions back = nlohmann::json(o).get<MotionFilterOptions>();
  EXPECT_EQ(back.gamma_min, 0.05);
  EXPECT_EQ(back.gamma_max, 0.5);
  EXPECT_EQ(back.max_sequence_length, 30);
  EXPECT_EQ(back.max_time_gap_s, 3.5);
  const MotionFilterOptions partial =
      nlohmann::json{{"gamma_min", 0.1}}.get<MotionFilterOptions>();
  EXPECT_EQ(partial.gamma_min, 0.1);
  EXPECT_EQ(partial.max_sequence_length, 50);
}

}  // namespace
}  // namespace lrod::discovery

namespace lrod::discovery {
namespace {

// The coordinator stores the sequencer's state with each batch of frames and resumes from it
// after a restart: the resumed decisions must be the uninterrupted ones.
TEST(MotionSequencer, RestoredStateDecidesLikeTheOriginal) {
  Stream s = StraightLine(0.3, 600);
  for (size_t i = 300; i < s.poses.size(); ++i) s.poses[i] = s.poses[i] * Yaw(Deg(0.4) * (i - 300));
  const std::vector<Decision> uninterrupted = Sequence(s);
  for (size_t cut : {1ul, 77ul, 299ul, 451ul}) {
    absl::StatusOr<MotionSequencer> first = MotionSequencer::Create({});
    ASSERT_TRUE(first.ok());
    std::vector<Decision> resumed;
    for (size_t i = 0; i < cut; ++i) resumed.push_back(*first->Push(s.timestamps[i], s.poses[i]));
    absl::StatusOr<MotionSequencer> second = MotionSequencer::Restore({}, first->state());
    ASSERT_TRUE(second.ok()) << second.status();
    for (size_t i = cut; i < s.poses.size(); ++i) {
      resumed.push_back(*second->Push(s.timestamps[i], s.poses[i]));
    }
    EXPECT_EQ(resumed, uninterrupted) << "cut at " << cut;
    EXPECT_EQ(second->frames_pushed(), s.poses.size());
  }
}

TEST(MotionSequencer, RestoreRejectsAnImpossibleState) {
  MotionSequencer::State state;
  state.frames_pushed = 3;
  state.frames_kept = 4;
  EXPECT_EQ(MotionSequencer::Restore({}, state).status().code(), absl::StatusCode::kInvalidArgument);
  state.frames_kept = 2;
  state.kept_in_sequence = 51;
  EXPECT_EQ(MotionSequencer::Restore({}, state).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace lrod::discovery
