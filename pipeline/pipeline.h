#pragma once
// Discovery end to end in one process (paper §III, DESIGN.md §1): frames from a Dataset,
// Θmotion / Θseq, candidates and their descriptors, the local step per sequence, the global
// step over all partial models, object models. Sequences are processed in parallel; results do
// not depend on the number of threads.

#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "dataset/dataset.h"
#include "dataset/open_dataset.h"
#include "discovery/candidate_generator.h"
#include "discovery/features.h"
#include "discovery/global_step.h"
#include "discovery/local_step.h"
#include "discovery/motion_filter.h"
#include "discovery/visual_odometry.h"

namespace lrod::pipeline {

// Every parameter of a run. Each member's defaults are the paper's; a config file (JSON) sets
// any subset: {"motion": {"gamma_min": 0.1}, "local": {"expression": "..."}, ...}.
struct PipelineOptions {
  DatasetOptions dataset;
  discovery::MotionFilterOptions motion;
  discovery::VisualOdometryOptions visual_odometry;  // used when the dataset has no poses
  // Candidate generator by name (CandidateGeneratorRegistry) and its options. Default "planes".
  std::string candidate_generator = "planes";
  nlohmann::json generator_options = nlohmann::json::object();
  discovery::FeatureOptions features;  // the local step's descriptors
  discovery::LocalStepOptions local;
  discovery::GlobalStepOptions global;
  // Worker threads; 0 = one per core. Default 0.
  int threads = 0;
  // Kept frames waiting for candidates at most (bounds memory). Default 32.
  int max_frames_in_flight = 32;
  // Return the partial models in PipelineResult::partial_model_list (diagnostics; not part of
  // the config file). Default false.
  bool keep_partial_models = false;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const PipelineOptions& o);
void from_json(const nlohmann::json& j, PipelineOptions& o);

// Parses a config file's JSON onto the defaults; errors name the offending key.
absl::StatusOr<PipelineOptions> OptionsFromJson(const nlohmann::json& config);

struct KeptFrame {
  uint64_t index = 0;
  double timestamp = 0.0;
  uint64_t sequence_id = 0;
};

// A candidate that became part of a partial model, with its pixel mask, for the results.
struct MemberCandidate {
  uint64_t id = 0;
  uint64_t frame_index = 0;
  double timestamp = 0.0;
  uint64_t sequence_id = 0;
  int width = 0;
  int height = 0;
  std::vector<uint32_t> pixels;  // ascending linear indices
  uint64_t partial_model_id = 0;
};

struct StageSeconds {
  double total = 0.0;
  double candidates = 0.0;  // generation + descriptors, summed over threads
  double local = 0.0;       // local steps, summed over threads
  double local_csg = 0.0;   // of local: building their CSGs (LocalStepResult::csg_seconds)
  double global = 0.0;
};

struct PipelineResult {
  std::string dataset;  // its description
  uint64_t frames_read = 0;
  uint64_t frames_kept = 0;
  uint64_t sequences = 0;
  uint64_t candidates = 0;
  uint64_t partial_models = 0;
  std::vector<KeptFrame> kept_frames;
  std::vector<MemberCandidate> members;  // ordered by id
  std::vector<discovery::ObjectModel> objects;
  std::vector<discovery::PartialModel> partial_model_list;  // with keep_partial_models, by id
  discovery::ConstraintCounters local_counters;
  discovery::ConstraintCounters global_counters;
  StageSeconds seconds;
};

struct Progress {
  uint64_t frames_read = 0;
  std::optional<size_t> frames_total;
  uint64_t frames_kept = 0;
  uint64_t sequences_done = 0;
  uint64_t partial_models = 0;
  std::string stage;  // "frames", "global", "done"
};
using ProgressCallback = std::function<void(const Progress&)>;

absl::StatusOr<PipelineResult> RunPipeline(Dataset& dataset, const PipelineOptions& options,
                                           const ProgressCallback& progress = {});

// Whether Θlocal sequences the stream (names `seq`): one local step per sequence, else one over
// the whole stream (`visual`).
bool ExpressionUsesSeq(const discovery::BoundExpression& local_theta);

// The two units of work that the pipeline, the embedded service and the workers share.

// The candidates of one kept frame with the local step's descriptors computed, all but the
// local FPFH (`features.fpfh_local`), the costliest: RunSequence computes it for the candidates
// that can pass the node constraints, a quarter fewer on the simulated streams. Their
// world-frame points are dropped (discovery::WorldPoints recomputes the same floats from the
// camera-frame points and the pose).
absl::StatusOr<std::vector<discovery::Candidate>> FrameCandidates(
    const discovery::CandidateGenerator& generator, const Frame& frame,
    const CameraIntrinsics& intrinsics, const discovery::FrameContext& context,
    const discovery::FeatureOptions& features);

// The local step of one sequence, and the masks of the candidates that made its partial models.
struct SequenceOutput {
  discovery::LocalStepResult local;
  std::vector<MemberCandidate> members;  // ordered by id
  uint64_t candidates = 0;
};
// options.features as ComputeNodeFeatures computes them: a local FPFH left uncapped
// (local_fpfh.max_descriptors 0, the default) keeps the descriptors Θ3D of Θlocal reads, at
// most its max_descriptors (default 128). That is the subset Θ3D would take of them all
// (FpfhOptions::max_descriptors), so the answers are the same, for less work and memory.
discovery::FeatureOptions NodeFeatures(const PipelineOptions& options);

// Computes the features of NodeFeatures(options) that candidates lack (FrameCandidates leaves
// out the local FPFH) for those whose node probability under every top-level conjunct of
// `local_theta` exceeds the CSG's p_min: under either cascade rule the CSG keeps no other
// node, and node constraints read no FPFH.
void ComputeNodeFeatures(std::span<discovery::Candidate> candidates,
                         const discovery::BoundExpression& local_theta, const PipelineOptions& options);

// `candidates` are consumed (their pixel lists move into the members); ComputeNodeFeatures
// runs first.
absl::StatusOr<SequenceOutput> RunSequence(std::vector<discovery::Candidate> candidates,
                                           const discovery::BoundExpression& local_theta,
                                           const PipelineOptions& options);

}  // namespace lrod::pipeline
