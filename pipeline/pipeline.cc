#include "pipeline/pipeline.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <deque>
#include <future>
#include <memory>

#include "absl/cleanup/cleanup.h"
#include "absl/strings/str_cat.h"
#include "common/status_macros.h"
#include "common/thread_pool.h"
#include "discovery/candidate_generator.h"
#include "discovery/constraints/shape3d.h"
#include "discovery/registry.h"

namespace lrod::pipeline {
namespace {

using discovery::BoundExpression;
using discovery::Candidate;
using discovery::ConstraintRegistry;
using Clock = std::chrono::steady_clock;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// Thread-safe accumulation of seconds spent in pool tasks.
class SecondsCounter {
 public:
  void Add(double s) { micros_.fetch_add(static_cast<int64_t>(s * 1e6)); }
  double seconds() const { return static_cast<double>(micros_.load()) / 1e6; }

 private:
  std::atomic<int64_t> micros_{0};
};


using CandidatesFuture = std::future<absl::StatusOr<std::vector<Candidate>>>;

struct OpenSequence {
  uint64_t group = 0;
  std::vector<CandidatesFuture> frames;
};

}  // namespace

bool ExpressionUsesSeq(const BoundExpression& theta) {
  for (const auto& name : discovery::NamesIn(theta.expr())) {
    if (name == "seq") return true;
  }
  return false;
}

absl::Status PipelineOptions::Validate() const {
  LROD_RETURN_IF_ERROR(dataset.Validate());
  LROD_RETURN_IF_ERROR(motion.Validate());
  LROD_RETURN_IF_ERROR(visual_odometry.Validate());
  LROD_RETURN_IF_ERROR(features.Validate());
  LROD_RETURN_IF_ERROR(local.Validate());
  LROD_RETURN_IF_ERROR(global.Validate());
  if (threads < 0) return absl::InvalidArgumentError("threads must be >= 0 (0 = one per core)");
  if (max_frames_in_flight < 1) return absl::InvalidArgumentError("max_frames_in_flight must be >= 1");
  if (discovery::CandidateGeneratorRegistry::Builtin().Find(candidate_generator) == nullptr) {
    return absl::InvalidArgumentError(absl::StrCat(
        "candidate_generator: unknown generator '", candidate_generator,
        "'; registered: ", discovery::CandidateGeneratorRegistry::Builtin().NameList()));
  }
  // The generator's own options, checked here so that a bad value stops `lrod run` before it
  // ingests anything rather than failing the job's first task.
  if (auto generator = discovery::CandidateGeneratorRegistry::Builtin().Create(
          candidate_generator, generator_options);
      !generator.ok()) {
    return generator.status();
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const PipelineOptions& o) {
  j = {{"dataset", o.dataset},
       {"motion", o.motion},
       {"visual_odometry", o.visual_odometry},
       {"candidate_generator", o.candidate_generator},
       {"generator_options", o.generator_options},
       {"features", o.features},
       {"local", o.local},
       {"global", o.global},
       {"threads", o.threads},
       {"max_frames_in_flight", o.max_frames_in_flight}};
  // Show the generator's effective options, defaults included.
  if (const auto* info = discovery::CandidateGeneratorRegistry::Builtin().Find(o.candidate_generator)) {
    nlohmann::json effective = info->default_options;
    effective.merge_patch(o.generator_options);
    j["generator_options"] = effective;
  }
}

void from_json(const nlohmann::json& j, PipelineOptions& o) {
  if (j.contains("dataset")) o.dataset = j.at("dataset").get<DatasetOptions>();
  if (j.contains("motion")) o.motion = j.at("motion").get<discovery::MotionFilterOptions>();
  if (j.contains("visual_odometry")) {
    o.visual_odometry = j.at("visual_odometry").get<discovery::VisualOdometryOptions>();
  }
  o.candidate_generator = j.value("candidate_generator", o.candidate_generator);
  if (j.contains("generator_options")) o.generator_options = j.at("generator_options");
  if (j.contains("features")) o.features = j.at("features").get<discovery::FeatureOptions>();
  if (j.contains("local")) o.local = j.at("local").get<discovery::LocalStepOptions>();
  if (j.contains("global")) o.global = j.at("global").get<discovery::GlobalStepOptions>();
  o.threads = j.value("threads", o.threads);
  o.max_frames_in_flight = j.value("max_frames_in_flight", o.max_frames_in_flight);
}

absl::StatusOr<PipelineOptions> OptionsFromJson(const nlohmann::json& config) {
  if (!config.is_object()) return absl::InvalidArgumentError("the configuration must be a JSON object");
  static const std::vector<std::string> kKeys = {
      "dataset", "motion", "visual_odometry", "candidate_generator", "generator_options",
      "features", "local", "global", "threads", "max_frames_in_flight"};
  for (const auto& [key, value] : config.items()) {
    if (std::find(kKeys.begin(), kKeys.end(), key) == kKeys.end()) {
      return absl::InvalidArgumentError(absl::StrCat("unknown configuration key '", key, "'"));
    }
  }
  PipelineOptions options;
  try {
    // Merge onto the defaults so nested objects override only what they name.
    nlohmann::json merged = options;
    merged.merge_patch(config);
    options = merged.get<PipelineOptions>();
  } catch (const nlohmann::json::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("configuration: ", e.what()));
  }
  LROD_RETURN_IF_ERROR(options.Validate());
  return options;
}

absl::StatusOr<std::vector<Candidate>> FrameCandidates(const discovery::CandidateGenerator& generator,
                                                       const Frame& frame,
                                                       const CameraIntrinsics& intrinsics,
                                                       const discovery::FrameContext& context,
                                                       const discovery::FeatureOptions& features) {
  LROD_ASSIGN_OR_RETURN(std::vector<Candidate> candidates, generator.Generate(frame, intrinsics, context));
  discovery::FeatureOptions per_frame = features;
  per_frame.fpfh_local = false;  // RunSequence computes it, for the candidates that need it
  for (Candidate& c : candidates) {
    discovery::ComputeFeatures(c, per_frame);
    // The world-frame points are pose * camera points, which discovery::WorldPoints recomputes
    // to the same floats where they are needed (the partial models); a sequence's candidates
    // wait for its local step, and this halves what they hold. A generator that gives world
    // points only keeps them.
    if (!c.points_camera.empty()) c.points_world = {};
  }
  return candidates;
}

discovery::FeatureOptions NodeFeatures(const PipelineOptions& options) {
  discovery::FeatureOptions features = options.features;
  if (features.local_fpfh.max_descriptors == 0) {
    discovery::Shape3dConstraint::Options shape3d;
    if (options.local.constraint_options.contains(discovery::Shape3dConstraint::kName)) {
      try {
        shape3d = options.local.constraint_options.at(discovery::Shape3dConstraint::kName)
                      .get<discovery::Shape3dConstraint::Options>();
      } catch (const nlohmann::json::exception&) {
        // Parsing Θlocal refused these options before any candidate was made; should they be
        // bad here anyway, every descriptor is kept, which gives the same answers.
        return features;
      }
    }
    features.local_fpfh.max_descriptors = shape3d.max_descriptors;
  }
  return features;
}

void ComputeNodeFeatures(std::span<Candidate> candidates, const BoundExpression& local_theta,
                         const PipelineOptions& options) {
  const std::vector<BoundExpression> conjuncts = local_theta.Conjuncts();
  const double p_min = options.local.csg.p_min;
  const discovery::FeatureOptions features = NodeFeatures(options);
  for (Candidate& c : candidates) {
    const bool can_be_a_node = std::all_of(conjuncts.begin(), conjuncts.end(), [&](const BoundExpression& e) {
      return e.NodeProbability(c, p_min, nullptr) > p_min;
    });
    if (can_be_a_node) discovery::ComputeMissingFeatures(c, features);
  }
}

absl::StatusOr<SequenceOutput> RunSequence(std::vector<Candidate> candidates,
                                           const BoundExpression& local_theta,
                                           const PipelineOptions& options) {
  SequenceOutput out;
  out.candidates = candidates.size();
  ComputeNodeFeatures(candidates, local_theta, options);
  LROD_ASSIGN_OR_RETURN(out.local, discovery::RunLocalStep(candidates, local_theta, options.local,
                                                           options.global.Features()));
  // Keep the masks of the candidates that made a partial model; drop everything else.
  std::unordered_map<uint64_t, uint64_t> model_of;
  for (const auto& pm : out.local.partial_models) {
    for (uint64_t id : pm.candidate_ids) model_of[id] = pm.id;
  }
  for (Candidate& c : candidates) {
    auto it = model_of.find(c.id);
    if (it == model_of.end()) continue;
    MemberCandidate m;
    m.id = c.id;
    m.frame_index = c.frame_id;
    m.timestamp = c.timestamp;
    m.sequence_id = c.sequence_id;
    m.width = c.image_width;
    m.height = c.image_height;
    m.pixels = std::move(c.pixels);
    m.partial_model_id = it->second;
    out.members.push_back(std::move(m));
  }
  std::sort(out.members.begin(), out.members.end(),
            [](const MemberCandidate& a, const MemberCandidate& b) { return a.id < b.id; });
  return out;
}

absl::StatusOr<PipelineResult> RunPipeline(Dataset& dataset, const PipelineOptions& options,
                                           const ProgressCallback& progress) {
  const Clock::time_point start = Clock::now();
  LROD_RETURN_IF_ERROR(options.Validate());
  const ConstraintRegistry& registry = ConstraintRegistry::Builtin();
  LROD_ASSIGN_OR_RETURN(BoundExpression local_theta,
                        BoundExpression::Parse(options.local.expression, registry,
                                               options.local.constraint_options));
  LROD_ASSIGN_OR_RETURN(BoundExpression global_theta,
                        BoundExpression::Parse(options.global.expression, registry,
                                               options.global.constraint_options));
  LROD_ASSIGN_OR_RETURN(std::unique_ptr<discovery::CandidateGenerator> generator,
                        discovery::CandidateGeneratorRegistry::Builtin().Create(
                            options.candidate_generator, options.generator_options));
  LROD_ASSIGN_OR_RETURN(discovery::MotionSequencer sequencer,
                        discovery::MotionSequencer::Create(options.motion));
  // Without Θseq in the expression (e.g. `visual`) the whole stream is one graph.
  const bool sequenced = ExpressionUsesSeq(local_theta);
  const CameraIntrinsics intrinsics = dataset.intrinsics();

  // Declared before the pool: its destructor drains queued tasks, which use these.
  SecondsCounter candidate_seconds, local_seconds, local_csg_seconds;
  ThreadPool pool(static_cast<unsigned>(options.threads));
  std::optional<discovery::VisualOdometry> odometry;

  PipelineResult result;
  result.dataset = dataset.description();
  Progress report;
  report.frames_total = dataset.size_hint();
  report.stage = "frames";

  std::optional<OpenSequence> open;  // the sequence receiving frames
  std::deque<std::future<absl::StatusOr<SequenceOutput>>> local_jobs;
  size_t frames_in_flight = 0;

  auto submit_local = [&](OpenSequence sequence) {
    auto frames = std::make_shared<std::vector<CandidatesFuture>>(std::move(sequence.frames));
    local_jobs.push_back(pool.Submit([&, frames]() -> absl::StatusOr<SequenceOutput> {
      std::vector<Candidate> candidates;
      for (auto& f : *frames) {
        LROD_ASSIGN_OR_RETURN(std::vector<Candidate> of_frame, f.get());
        for (auto& c : of_frame) candidates.push_back(std::move(c));
      }
      const Clock::time_point t0 = Clock::now();
      LROD_ASSIGN_OR_RETURN(SequenceOutput out, RunSequence(std::move(candidates), local_theta, options));
      local_seconds.Add(SecondsSince(t0));
      local_csg_seconds.Add(out.local.csg_seconds);
      return out;
    }));
  };

  std::vector<discovery::PartialModel> partial_models;
  // Collects finished local jobs in submission order (deterministic), waiting when `wait`.
  auto collect = [&](bool wait, size_t keep_at_most) -> absl::Status {
    while (!local_jobs.empty()) {
      auto& front = local_jobs.front();
      if (!wait && local_jobs.size() <= keep_at_most &&
          front.wait_for(std::chrono::seconds(0)) != std::future_status::ready) {
        break;
      }
      LROD_ASSIGN_OR_RETURN(SequenceOutput out, front.get());
      local_jobs.pop_front();
      result.candidates += out.candidates;
      result.local_counters.Merge(out.local.counters);
      for (auto& m : out.members) result.members.push_back(std::move(m));
      for (auto& pm : out.local.partial_models) partial_models.push_back(std::move(pm));
      ++report.sequences_done;
      report.partial_models = partial_models.size();
    }
    return absl::OkStatus();
  };

  // Θmotion runs on the poses before any image is decoded: readers that can skip decoding do so
  // for the frames it drops. Frames without a pose need their images for visual odometry.
  std::optional<discovery::MotionSequencer::Decision> decided;
  absl::Status filter_error;
  dataset.set_image_filter([&](const Frame& metadata) {
    if (!metadata.pose.has_value()) return true;
    absl::StatusOr<discovery::MotionSequencer::Decision> d =
        sequencer.Push(metadata.timestamp, *metadata.pose);
    if (!d.ok()) {
      filter_error = absl::InvalidArgumentError(absl::StrCat(metadata.source, ": ", d.status().message()));
      return false;
    }
    decided = *d;
    return d->kept;
  });
  absl::Cleanup clear_filter = [&dataset] { dataset.set_image_filter(nullptr); };

  for (;;) {
    LROD_ASSIGN_OR_RETURN(std::optional<Frame> next, dataset.Next());
    LROD_RETURN_IF_ERROR(filter_error);
    if (!next.has_value()) break;
    Frame frame = std::move(*next);
    ++result.frames_read;
    report.frames_read = result.frames_read;

    Eigen::Isometry3d pose;
    if (frame.pose.has_value()) {
      pose = *frame.pose;
    } else {
      if (!odometry.has_value()) {
        LROD_ASSIGN_OR_RETURN(discovery::VisualOdometry vo,
                              discovery::VisualOdometry::Create(intrinsics, options.visual_odometry));
        odometry.emplace(std::move(vo));
      }
      LROD_ASSIGN_OR_RETURN(discovery::VisualOdometry::Result tracked, odometry->Track(frame));
      if (!tracked.tracked) sequencer.StartNewSequence();
      pose = tracked.pose;
      frame.pose = pose;
    }
    discovery::MotionSequencer::Decision decision;
    if (decided.has_value()) {
      decision = *decided;
      decided.reset();
    } else {
      LROD_ASSIGN_OR_RETURN(decision, sequencer.Push(frame.timestamp, pose));
    }
    if (!decision.kept) continue;
    ++result.frames_kept;
    report.frames_kept = result.frames_kept;
    result.kept_frames.push_back({frame.index, frame.timestamp, decision.sequence_id});

    const uint64_t group = sequenced ? decision.sequence_id : 0;
    if (open.has_value() && open->group != group) {
      submit_local(std::move(*open));
      open.reset();
      frames_in_flight = 0;
    }
    if (!open.has_value()) open = OpenSequence{group, {}};

    discovery::FrameContext context;
    context.frame_id = frame.index;
    context.sequence_id = decision.sequence_id;
    context.frame_kept = true;
    auto shared_frame = std::make_shared<Frame>(std::move(frame));
    open->frames.push_back(pool.Submit(
        [&, shared_frame, context]() -> absl::StatusOr<std::vector<Candidate>> {
          const Clock::time_point t0 = Clock::now();
          LROD_ASSIGN_OR_RETURN(std::vector<Candidate> candidates,
                                FrameCandidates(*generator, *shared_frame, intrinsics, context,
                                                options.features));
          candidate_seconds.Add(SecondsSince(t0));
          return candidates;
        }));
    ++frames_in_flight;
    // Bound memory: wait for the oldest frames of the open sequence, and for local steps.
    if (frames_in_flight >= static_cast<size_t>(options.max_frames_in_flight)) {
      auto& frames = open->frames;
      frames[frames.size() - frames_in_flight].wait();
      --frames_in_flight;
    }
    LROD_RETURN_IF_ERROR(collect(false, 2 * pool.size()));
    if (progress && result.frames_read % 16 == 0) progress(report);
  }
  if (open.has_value()) {
    submit_local(std::move(*open));
    open.reset();
  }
  LROD_RETURN_IF_ERROR(collect(true, 0));
  result.sequences = report.sequences_done;
  result.partial_models = partial_models.size();
  std::sort(result.members.begin(), result.members.end(),
            [](const MemberCandidate& a, const MemberCandidate& b) { return a.id < b.id; });
  std::sort(partial_models.begin(), partial_models.end(),
            [](const auto& a, const auto& b) { return a.id < b.id; });

  report.stage = "global";
  if (progress) progress(report);
  const Clock::time_point global_start = Clock::now();
  LROD_ASSIGN_OR_RETURN(discovery::GlobalStepResult global,
                        discovery::RunGlobalStep(partial_models, global_theta, options.global));
  result.seconds.global = SecondsSince(global_start);
  result.objects = std::move(global.objects);
  if (options.keep_partial_models) result.partial_model_list = std::move(partial_models);
  result.global_counters = std::move(global.counters);
  result.seconds.candidates = candidate_seconds.seconds();
  result.seconds.local = local_seconds.seconds();
  result.seconds.local_csg = local_csg_seconds.seconds();
  result.seconds.total = SecondsSince(start);
  report.stage = "done";
  if (progress) progress(report);
  return result;
}

}  // namespace lrod::pipeline
