#pragma once
// The paper's evaluation (§VII-B, Table III; DESIGN.md §7) of a run's results against a dataset's
// ground truth. Definitions, with the choices the paper leaves open, are in docs/FORMATS.md,
// "Evaluation". Pure: reads only through the Dataset interface.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "dataset/dataset.h"
#include "results/results.h"

namespace lrod::eval {

struct EvalOptions {
  // A candidate is pure when MORE than this share of its pixels lie on one ground-truth object
  // (background, label 0, is no object). Default 0.8.
  double candidate_pure_share = 0.8;
  // A model passes candidate purity when MORE than this share of its candidates are pure.
  // Default 0.8.
  double model_candidate_purity = 0.8;
  // A model passes group purity when AT LEAST this share of its pure candidates lie on its
  // dominant object. Default 1.0 (the paper's 100%).
  double group_purity = 1.0;
  // A model passes 3D purity when it covers MORE than this share of the voxels of its object's
  // surface visible in the kept frames. Default 0.8.
  double coverage = 0.8;
  // Edge of the voxels that measure surfaces, metres. Default 0.01.
  double voxel_size = 0.01;
  // A visible-surface voxel counts as covered when the model's pixels hit a voxel within this
  // many voxels of it (Chebyshev distance). Sensor depth noise scatters one surface over a
  // shell a few voxels thick, and the union over all kept frames fills more of that shell than
  // the few frames of one model do; 1 absorbs that, 0 compares voxels exactly. Default 1.
  int coverage_tolerance_voxels = 1;
  // Depth noise widens that slack where the object was only seen from afar: a visible voxel
  // whose nearest observation was at depth z counts as covered within
  // clamp(ceil(3 sigma(z) / voxel_size), coverage_tolerance_voxels, max_coverage_tolerance_voxels)
  // voxels, sigma(z) = depth_noise_base + depth_noise_per_m2 * z^2 metres (the sensor's axial
  // noise; defaults 0.001 m and 0.0015 m^-1, about a Kinect v1's: 2.5 mm at 1 m, 1.45 cm at
  // 3 m). Without it, the few hundred pixels of an object across the room scatter over a shell
  // up to ten voxels thick that no model of its near views can cover, however complete. Both 0
  // give the fixed tolerance. max_coverage_tolerance_voxels default 5, in
  // [coverage_tolerance_voxels, 5].
  double depth_noise_base = 0.001;
  double depth_noise_per_m2 = 0.0015;
  int max_coverage_tolerance_voxels = 5;
  // A listed object counts as a ground-truth object (the recall's denominator) only when some
  // frame of the dataset shows at least this many of its pixels with a depth reading (or when a
  // model of it is correct). Default 100.
  int min_visible_pixels = 100;
  // A ground-truth object is "segmented" when a pure candidate covers MORE than this share of
  // its pixels in the candidate's frame (reported as candidate_recall). Default 0.5.
  double candidate_cover_share = 0.5;
  // Precision level for the reported recall_at_precision. Default 0.9.
  double precision_level = 0.9;
  // Largest difference between a kept frame's timestamp in the results and in the dataset
  // before the results are refused as made from another dataset, seconds. Default 0.001.
  double timestamp_tolerance = 0.001;
  // Frames without ground_truth_pose are taken at the world origin (single-view datasets);
  // otherwise such a kept frame is an error. Default false.
  bool allow_missing_pose = false;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const EvalOptions& o);
void from_json(const nlohmann::json& j, EvalOptions& o);

enum class ModelCategory { kCorrect, kValid, kInvalid };
std::string CategoryName(ModelCategory c);  // "correct", "valid", "invalid"

// One discovered object model, judged.
struct ModelEvaluation {
  uint64_t model_id = 0;
  size_t cluster_size = 0;      // member candidates
  size_t pure_candidates = 0;   // of those, pure ones
  double candidate_purity = 0;  // pure_candidates / cluster_size
  // The object most of its pure candidates lie on (ties: the smaller id); none without any.
  std::optional<uint32_t> object;
  double group_purity = 0;      // share of pure candidates on `object`; 0 without any
  double coverage = 0;          // 3D purity: covered / visible surface voxels of `object`
  bool object_in_gt = false;
  ModelCategory category = ModelCategory::kInvalid;
  std::string reason;  // why invalid: the first criterion that failed; empty otherwise
};

enum class ObjectStatus { kFound, kSplit, kMerged, kMissed, kNotVisible };
std::string StatusName(ObjectStatus s);  // "found", "split", "merged", "missed", "not_visible"

// One ground-truth object (listed in the dataset, or a label id the images use).
struct ObjectEvaluation {
  uint32_t id = 0;
  std::string name;
  bool in_gt = true;
  bool listed = true;            // in GroundTruthObjects(); false for label ids seen only in images
  size_t max_frame_pixels = 0;   // most pixels with depth in one frame of the dataset
  size_t visible_voxels = 0;     // its surface over the kept frames
  // found: exactly one model passes all purities with it as object (correct when in_gt, valid
  // otherwise); split: several do; merged: none does, and it shares a model with another object
  // (its pure candidates sit in a model that also holds pure candidates of another object);
  // missed: neither; not_visible: below min_visible_pixels everywhere and no passing model.
  ObjectStatus status = ObjectStatus::kMissed;
  std::vector<uint64_t> passing_models;  // the models that pass with it as object
  std::vector<uint64_t> shared_models;   // models it shares with another object
  double best_coverage = 0;              // largest coverage of it by any model
  double best_candidate_cover = 0;       // largest share of its frame pixels one pure candidate covers
  bool counts_for_recall = false;        // in_gt and (visible or found/split)
};

// One point of the P-R curve: the models with cluster size >= min_cluster_size.
struct PrPoint {
  size_t min_cluster_size = 0;
  size_t models = 0;
  size_t correct = 0;
  size_t valid = 0;
  size_t unique_correct_objects = 0;
  double precision = 0;  // (correct + valid) / models
  double recall = 0;     // unique_correct_objects / gt_objects
  double f1 = 0;         // 2PR / (P + R), 0 when P + R = 0
};

struct EvalReport {
  // All models (the curve's first point).
  size_t models = 0;
  size_t correct = 0;
  size_t valid = 0;
  size_t invalid = 0;
  size_t gt_objects = 0;         // in_gt objects that count for recall
  size_t gt_objects_listed = 0;  // in_gt objects the dataset lists
  double precision = 0;
  double recall = 0;
  double avg_f1 = 0;              // mean F1 over the P-R curve's points
  double max_recall = 0;          // largest recall on the curve ...
  double precision_at_max_recall = 0;  // ... and the best precision reaching it
  double recall_at_precision = 0;  // largest recall among points with precision >= precision_level
  size_t candidates = 0;           // stored candidates evaluated
  size_t pure_candidates = 0;
  double candidate_purity = 0;     // pure_candidates / candidates
  double group_purity = 0;         // mean over models
  double candidate_recall = 0;     // share of gt objects with a pure candidate covering them
  size_t frames_read = 0;          // dataset frames read
  size_t kept_frames = 0;          // the run's kept frames (all found in the dataset)
  std::vector<PrPoint> pr_curve;   // ascending min_cluster_size
  std::vector<ModelEvaluation> per_model;    // in the results' object order
  std::vector<ObjectEvaluation> per_object;  // ascending id
  EvalOptions options;

  // The report as JSON: the fields above by name, pr_curve as a list of {"min_cluster_size",
  // "precision", "recall", "f1", "models", "correct", "valid", "unique_correct_objects"}.
  nlohmann::json ToJson() const;
  // Human summary: headline numbers, the P-R curve and the per-object table.
  std::string Summary() const;
};

// Called after each dataset frame: frames read so far and the dataset's size hint.
using ProgressFn = std::function<void(size_t frames_read, std::optional<size_t> total)>;

// Reads every frame of `gt` once (labels, depth, ground_truth_pose, in constant memory apart
// from the voxel sets of the surfaces) and judges every object of `results`. Errors:
// INVALID_ARGUMENT for bad options, a kept frame the dataset lacks or whose timestamp differs,
// a kept frame without labels / depth / pose, image sizes that disagree; the dataset's own errors.
absl::StatusOr<EvalReport> Evaluate(Dataset& gt, const results::RunResults& results,
                                    const EvalOptions& options = {},
                                    const ProgressFn& progress = nullptr);

// The curve for judged models: one point per distinct cluster size t, models with size >= t.
std::vector<PrPoint> PrCurve(const std::vector<ModelEvaluation>& models, size_t gt_objects);
// Mean F1 over the points; 0 for an empty curve.
double AverageF1(const std::vector<PrPoint>& curve);

}  // namespace lrod::eval
