#include "eval/evaluate.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "common/status_macros.h"

namespace lrod::eval {
namespace {

using results::CandidateRecord;
using results::RunResults;

using VoxelSet = std::unordered_set<uint64_t>;

// 21 bits per axis around the origin: +-10 km at 1 cm voxels.
uint64_t VoxelKey(const Eigen::Vector3d& p, double voxel) {
  constexpr int64_t kBias = int64_t{1} << 20;
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  auto axis = [&](double v) {
    return static_cast<uint64_t>(static_cast<int64_t>(std::floor(v / voxel)) + kBias) & kMask;
  };
  return axis(p.x()) | (axis(p.y()) << 21) | (axis(p.z()) << 42);
}

// The visible surface: each voxel with the smallest depth it was seen from.
using VisibleSet = std::unordered_map<uint64_t, float>;

// The tolerance of a visible voxel last seen no nearer than depth z (EvalOptions).
int ToleranceAt(float z, const EvalOptions& o) {
  const int base = o.coverage_tolerance_voxels;
  const double sigma = o.depth_noise_base + o.depth_noise_per_m2 * static_cast<double>(z) * z;
  if (!(sigma > 0.0)) return base;
  const int wanted = static_cast<int>(std::ceil(3.0 * sigma / o.voxel_size - 1e-9));
  return std::clamp(wanted, base, std::max(base, o.max_coverage_tolerance_voxels));
}

// The visible voxels with a hit voxel within their tolerance (Chebyshev). Hits are voxels of the
// same pixels as the visible set, so with tolerance 0 everywhere this is |hits|.
size_t CoveredCount(const VoxelSet& hits, const VisibleSet& visible, const EvalOptions& options) {
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  size_t covered = 0;
  for (const auto& [key, depth] : visible) {
    if (hits.contains(key)) {
      ++covered;
      continue;
    }
    const int t = ToleranceAt(depth, options);
    const int64_t x = static_cast<int64_t>(key & kMask);
    const int64_t y = static_cast<int64_t>((key >> 21) & kMask);
    const int64_t z = static_cast<int64_t>((key >> 42) & kMask);
    bool found = false;
    for (int64_t dz = -t; dz <= t && !found; ++dz) {
      for (int64_t dy = -t; dy <= t && !found; ++dy) {
        for (int64_t dx = -t; dx <= t; ++dx) {
          const uint64_t n = (static_cast<uint64_t>(x + dx) & kMask) |
                             ((static_cast<uint64_t>(y + dy) & kMask) << 21) |
                             ((static_cast<uint64_t>(z + dz) & kMask) << 42);
          if (hits.contains(n)) {
            found = true;
            break;
          }
        }
      }
    }
    if (found) ++covered;
  }
  return covered;
}

// What the pass over the dataset learns about one ground-truth object.
struct ObjectAccumulator {
  std::string name;
  bool in_gt = true;
  bool listed = false;
  size_t max_frame_pixels = 0;
  double best_candidate_cover = 0;
  VisibleSet visible;  // surface voxels over the kept frames
};

absl::Status CheckFrame(const Frame& frame, const CameraIntrinsics& k, bool allow_missing_pose) {
  const std::string where = absl::StrCat("frame ", frame.index, " (", frame.source, ")");
  if (frame.labels.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(where, " is a kept frame of the run but has no ground-truth labels"));
  }
  if (frame.labels.type() != CV_16UC1) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": labels are not 16-bit single channel"));
  }
  if (frame.depth.empty() || frame.depth.type() != CV_32FC1) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": no depth in metres (CV_32FC1)"));
  }
  if (frame.depth.size() != frame.labels.size()) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": depth ", frame.depth.cols, "x",
                                                   frame.depth.rows, " but labels ",
                                                   frame.labels.cols, "x", frame.labels.rows));
  }
  if (frame.labels.cols != k.width || frame.labels.rows != k.height) {
    return absl::InvalidArgumentError(absl::StrCat(where, ": image ", frame.labels.cols, "x",
                                                   frame.labels.rows, " but the intrinsics say ",
                                                   k.width, "x", k.height));
  }
  if (!frame.ground_truth_pose && !allow_missing_pose) {
    return absl::InvalidArgumentError(absl::StrCat(
        where, " has no ground-truth pose, which 3D purity needs (allow_missing_pose takes "
               "frames without one at the world origin)"));
  }
  return absl::OkStatus();
}

bool Passes(double value, double threshold) { return value > threshold; }

}  // namespace

absl::Status EvalOptions::Validate() const {
  auto share = [](double v, const char* name) -> absl::Status {
    if (!(v >= 0.0 && v <= 1.0)) {
      return absl::InvalidArgumentError(absl::StrCat("eval.", name, " must be in [0, 1], got ", v));
    }
    return absl::OkStatus();
  };
  LROD_RETURN_IF_ERROR(share(candidate_pure_share, "candidate_pure_share"));
  LROD_RETURN_IF_ERROR(share(model_candidate_purity, "model_candidate_purity"));
  LROD_RETURN_IF_ERROR(share(group_purity, "group_purity"));
  LROD_RETURN_IF_ERROR(share(coverage, "coverage"));
  LROD_RETURN_IF_ERROR(share(candidate_cover_share, "candidate_cover_share"));
  LROD_RETURN_IF_ERROR(share(precision_level, "precision_level"));
  if (!(voxel_size >= 1e-4 && voxel_size <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("eval.voxel_size must be in [0.0001, 1] metres, got ", voxel_size));
  }
  if (coverage_tolerance_voxels < 0 || coverage_tolerance_voxels > 5) {
    return absl::InvalidArgumentError(absl::StrCat(
        "eval.coverage_tolerance_voxels must be in [0, 5], got ", coverage_tolerance_voxels));
  }
  if (!(depth_noise_base >= 0.0 && depth_noise_base <= 0.1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("eval.depth_noise_base must be in [0, 0.1] metres, got ", depth_noise_base));
  }
  if (!(depth_noise_per_m2 >= 0.0 && depth_noise_per_m2 <= 0.1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "eval.depth_noise_per_m2 must be in [0, 0.1] per metre, got ", depth_noise_per_m2));
  }
  if (max_coverage_tolerance_voxels < coverage_tolerance_voxels || max_coverage_tolerance_voxels > 5) {
    return absl::InvalidArgumentError(absl::StrCat(
        "eval.max_coverage_tolerance_voxels must be in [coverage_tolerance_voxels (",
        coverage_tolerance_voxels, "), 5], got ", max_coverage_tolerance_voxels));
  }
  if (min_visible_pixels < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("eval.min_visible_pixels must be >= 1, got ", min_visible_pixels));
  }
  if (!(timestamp_tolerance >= 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("eval.timestamp_tolerance must be >= 0, got ", timestamp_tolerance));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const EvalOptions& o) {
  j = nlohmann::json{{"candidate_pure_share", o.candidate_pure_share},
                     {"model_candidate_purity", o.model_candidate_purity},
                     {"group_purity", o.group_purity},
                     {"coverage", o.coverage},
                     {"voxel_size", o.voxel_size},
                     {"coverage_tolerance_voxels", o.coverage_tolerance_voxels},
                     {"depth_noise_base", o.depth_noise_base},
                     {"depth_noise_per_m2", o.depth_noise_per_m2},
                     {"max_coverage_tolerance_voxels", o.max_coverage_tolerance_voxels},
                     {"min_visible_pixels", o.min_visible_pixels},
                     {"candidate_cover_share", o.candidate_cover_share},
                     {"precision_level", o.precision_level},
                     {"timestamp_tolerance", o.timestamp_tolerance},
                     {"allow_missing_pose", o.allow_missing_pose}};
}

void from_json(const nlohmann::json& j, EvalOptions& o) {
  o.candidate_pure_share = j.value("candidate_pure_share", o.candidate_pure_share);
  o.model_candidate_purity = j.value("model_candidate_purity", o.model_candidate_purity);
  o.group_purity = j.value("group_purity", o.group_purity);
  o.coverage = j.value("coverage", o.coverage);
  o.voxel_size = j.value("voxel_size", o.voxel_size);
  o.coverage_tolerance_voxels = j.value("coverage_tolerance_voxels", o.coverage_tolerance_voxels);
  o.depth_noise_base = j.value("depth_noise_base", o.depth_noise_base);
  o.depth_noise_per_m2 = j.value("depth_noise_per_m2", o.depth_noise_per_m2);
  o.max_coverage_tolerance_voxels =
      j.value("max_coverage_tolerance_voxels", o.max_coverage_tolerance_voxels);
  o.min_visible_pixels = j.value("min_visible_pixels", o.min_visible_pixels);
  o.candidate_cover_share = j.value("candidate_cover_share", o.candidate_cover_share);
  o.precision_level = j.value("precision_level", o.precision_level);
  o.timestamp_tolerance = j.value("timestamp_tolerance", o.timestamp_tolerance);
  o.allow_missing_pose = j.value("allow_missing_pose", o.allow_missing_pose);
}

std::string CategoryName(ModelCategory c) {
  switch (c) {
    case ModelCategory::kCorrect: return "correct";
    case ModelCategory::kValid: return "valid";
    case ModelCategory::kInvalid: return "invalid";
  }
  return "?";
}

std::string StatusName(ObjectStatus s) {
  switch (s) {
    case ObjectStatus::kFound: return "found";
    case ObjectStatus::kSplit: return "split";
    case ObjectStatus::kMerged: return "merged";
    case ObjectStatus::kMissed: return "missed";
    case ObjectStatus::kNotVisible: return "not_visible";
  }
  return "?";
}

std::vector<PrPoint> PrCurve(const std::vector<ModelEvaluation>& models, size_t gt_objects) {
  std::set<size_t> thresholds;
  for (const ModelEvaluation& m : models) thresholds.insert(m.cluster_size);
  std::vector<PrPoint> curve;
  for (size_t t : thresholds) {
    PrPoint p;
    p.min_cluster_size = t;
    std::set<uint32_t> correct_objects;
    for (const ModelEvaluation& m : models) {
      if (m.cluster_size < t) continue;
      ++p.models;
      if (m.category == ModelCategory::kCorrect) {
        ++p.correct;
        correct_objects.insert(*m.object);
      } else if (m.category == ModelCategory::kValid) {
        ++p.valid;
      }
    }
    p.unique_correct_objects = correct_objects.size();
    p.precision = static_cast<double>(p.correct + p.valid) / static_cast<double>(p.models);
    p.recall = gt_objects == 0 ? 0.0
                               : static_cast<double>(p.unique_correct_objects) /
                                     static_cast<double>(gt_objects);
    p.f1 = p.precision + p.recall > 0 ? 2 * p.precision * p.recall / (p.precision + p.recall) : 0;
    curve.push_back(p);
  }
  return curve;
}

double AverageF1(const std::vector<PrPoint>& curve) {
  if (curve.empty()) return 0.0;
  double sum = 0;
  for (const PrPoint& p : curve) sum += p.f1;
  return sum / static_cast<double>(curve.size());
}

absl::StatusOr<EvalReport> Evaluate(Dataset& gt, const RunResults& results,
                                    const EvalOptions& options, const ProgressFn& progress) {
  LROD_RETURN_IF_ERROR(options.Validate());
  if (absl::Status s = results.Validate(); !s.ok()) {
    return absl::InvalidArgumentError(absl::StrCat("results: ", s.message()));
  }

  // The ground-truth object list; without one, every label id in the images is an object.
  std::map<uint32_t, ObjectAccumulator> objects;
  absl::StatusOr<std::vector<GroundTruthObject>> listed = gt.GroundTruthObjects();
  const bool have_list = listed.ok();
  if (!listed.ok() && !absl::IsNotFound(listed.status())) return listed.status();
  if (have_list) {
    for (const GroundTruthObject& o : *listed) {
      ObjectAccumulator& a = objects[o.id];
      a.name = o.name;
      a.in_gt = o.in_gt;
      a.listed = true;
    }
  }
  auto object_for = [&](uint32_t label) -> ObjectAccumulator& {
    auto [it, inserted] = objects.try_emplace(label);
    if (inserted) {
      it->second.name = have_list ? "(unlisted)" : absl::StrCat("label ", label);
      it->second.in_gt = !have_list;  // an id missing from a given list is no ground truth
    }
    return it->second;
  };

  std::unordered_map<uint64_t, const results::KeptFrame*> kept;
  for (const results::KeptFrame& f : results.frames) kept.emplace(f.index, &f);
  std::unordered_map<uint64_t, size_t> model_of_object;
  for (size_t m = 0; m < results.objects.size(); ++m) model_of_object[results.objects[m].id] = m;
  std::unordered_map<uint64_t, std::vector<size_t>> candidates_of_frame;
  for (size_t c = 0; c < results.candidates.size(); ++c) {
    candidates_of_frame[results.candidates[c].frame_index].push_back(c);
  }

  std::vector<std::optional<uint32_t>> pure_object(results.candidates.size());
  // Per model, per ground-truth object: voxels of its pixels inside the model's member masks.
  std::vector<std::map<uint32_t, VoxelSet>> model_voxels(results.objects.size());

  const CameraIntrinsics& k = gt.intrinsics();
  std::vector<uint64_t> voxel_of_pixel;
  std::vector<size_t> all_pixels(size_t{1} << 16);
  std::vector<size_t> with_depth(size_t{1} << 16);
  EvalReport report;
  report.options = options;
  size_t kept_seen = 0;
  uint64_t last_index = 0;
  while (true) {
    LROD_ASSIGN_OR_RETURN(std::optional<Frame> next, gt.Next());
    if (!next) break;
    const Frame& frame = *next;
    ++report.frames_read;
    last_index = frame.index;
    const auto kept_it = kept.find(frame.index);
    const bool is_kept = kept_it != kept.end();
    if (is_kept) {
      LROD_RETURN_IF_ERROR(CheckFrame(frame, k, options.allow_missing_pose));
      const double dt = std::abs(kept_it->second->timestamp - frame.timestamp);
      if (dt > options.timestamp_tolerance) {
        return absl::InvalidArgumentError(absl::StrFormat(
            "frame %d (%s): the results have it at t=%.6f s, the dataset at t=%.6f s; were "
            "the results made from this dataset?",
            frame.index, frame.source, kept_it->second->timestamp, frame.timestamp));
      }
      ++kept_seen;
    }
    if (!frame.labels.empty() && frame.labels.type() == CV_16UC1) {
      const bool has_depth = !frame.depth.empty() && frame.depth.type() == CV_32FC1 &&
                             frame.depth.size() == frame.labels.size();
      const int width = frame.labels.cols;
      const int height = frame.labels.rows;
      const Eigen::Isometry3d pose = frame.ground_truth_pose.value_or(Eigen::Isometry3d::Identity());
      if (is_kept) voxel_of_pixel.assign(static_cast<size_t>(width) * height, 0);
      // Labelled pixels per id in this frame: all, and those with a depth reading.
      std::fill(all_pixels.begin(), all_pixels.end(), 0);
      std::fill(with_depth.begin(), with_depth.end(), 0);
      for (int v = 0; v < height; ++v) {
        const uint16_t* labels = frame.labels.ptr<uint16_t>(v);
        const float* depth = has_depth ? frame.depth.ptr<float>(v) : nullptr;
        for (int u = 0; u < width; ++u) {
          const uint32_t label = labels[u];
          if (label == 0) continue;
          ++all_pixels[label];
          const float z = depth ? depth[u] : 0.0f;
          if (!(z > 0.0f) || !std::isfinite(z)) continue;
          ++with_depth[label];
          if (!is_kept) continue;
          const Eigen::Vector3d camera((u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z);
          const uint64_t key = VoxelKey(pose * camera, options.voxel_size);
          voxel_of_pixel[static_cast<size_t>(v) * width + u] = key;
          auto [seen, inserted] = object_for(label).visible.try_emplace(key, z);
          if (!inserted) seen->second = std::min(seen->second, z);
        }
      }
      for (size_t label = 1; label < with_depth.size(); ++label) {
        if (all_pixels[label] == 0) continue;
        ObjectAccumulator& a = object_for(static_cast<uint32_t>(label));
        a.max_frame_pixels = std::max(a.max_frame_pixels, with_depth[label]);
      }
      if (is_kept) {
        auto cit = candidates_of_frame.find(frame.index);
        for (size_t ci : cit == candidates_of_frame.end() ? std::vector<size_t>{} : cit->second) {
          const CandidateRecord& c = results.candidates[ci];
          if (c.image_width != width || c.image_height != height) {
            return absl::InvalidArgumentError(absl::StrCat(
                "candidate ", c.id, ": mask of ", c.image_width, "x", c.image_height,
                " but frame ", frame.index, " (", frame.source, ") is ", width, "x", height));
          }
          std::map<uint32_t, size_t> on_label;
          // The member's model, or nullptr for an unclustered candidate.
          std::map<uint32_t, VoxelSet>* model =
              c.object_id ? &model_voxels[model_of_object.at(*c.object_id)] : nullptr;
          for (uint32_t p : c.pixels) {
            const uint32_t label = frame.labels.at<uint16_t>(static_cast<int>(p / width),
                                                             static_cast<int>(p % width));
            ++on_label[label];
            if (label == 0 || !model) continue;
            const float z = frame.depth.at<float>(static_cast<int>(p / width), static_cast<int>(p % width));
            if (!(z > 0.0f) || !std::isfinite(z)) continue;
            (*model)[label].insert(voxel_of_pixel[p]);
          }
          uint32_t top = 0;
          size_t top_count = 0;
          for (const auto& [label, n] : on_label) {
            if (label != 0 && n > top_count) {
              top = label;
              top_count = n;
            }
          }
          if (top_count == 0) continue;
          const double share = static_cast<double>(top_count) / static_cast<double>(c.pixels.size());
          if (!Passes(share, options.candidate_pure_share)) continue;
          pure_object[ci] = top;
          ObjectAccumulator& a = object_for(top);
          a.best_candidate_cover = std::max(
              a.best_candidate_cover,
              static_cast<double>(top_count) / static_cast<double>(all_pixels[top]));
        }
      }
    }
    if (progress) progress(report.frames_read, gt.size_hint());
  }
  if (kept_seen != results.frames.size()) {
    for (const results::KeptFrame& f : results.frames) {
      if (report.frames_read == 0 || f.index > last_index) {
        return absl::InvalidArgumentError(absl::StrCat(
            "the results keep frame ", f.index, " (t=", f.timestamp, " s), but ", gt.description(),
            " ends after ", report.frames_read, " frames; were the results made from this dataset?"));
      }
    }
    return absl::InvalidArgumentError(absl::StrCat(
        "only ", kept_seen, " of the ", results.frames.size(), " kept frames of the results are in ",
        gt.description(), "; were the results made from this dataset?"));
  }
  report.kept_frames = kept_seen;

  // Judge each model.
  std::map<uint32_t, std::vector<uint64_t>> passing_models;
  std::map<uint32_t, std::vector<uint64_t>> shared_models;
  std::map<uint32_t, double> best_coverage;
  std::unordered_map<uint64_t, size_t> candidate_index;
  for (size_t c = 0; c < results.candidates.size(); ++c) candidate_index[results.candidates[c].id] = c;
  for (size_t m = 0; m < results.objects.size(); ++m) {
    const results::ObjectRecord& o = results.objects[m];
    ModelEvaluation e;
    e.model_id = o.id;
    e.cluster_size = o.cluster_size();
    std::map<uint32_t, size_t> on_object;
    for (uint64_t id : o.candidate_ids) {
      const std::optional<uint32_t>& p = pure_object[candidate_index.at(id)];
      if (!p) continue;
      ++e.pure_candidates;
      ++on_object[*p];
    }
    e.candidate_purity = e.cluster_size == 0 ? 0.0
                                             : static_cast<double>(e.pure_candidates) /
                                                   static_cast<double>(e.cluster_size);
    size_t top_count = 0;
    for (const auto& [object, n] : on_object) {
      if (n > top_count) {
        e.object = object;
        top_count = n;
      }
    }
    for (const auto& [object, voxels] : model_voxels[m]) {
      const VisibleSet& visible = objects.at(object).visible;
      if (visible.empty()) continue;
      const double cover =
          static_cast<double>(CoveredCount(voxels, visible, options)) /
          static_cast<double>(visible.size());
      best_coverage[object] = std::max(best_coverage[object], cover);
      if (e.object == object) e.coverage = cover;
    }
    if (on_object.size() >= 2) {
      for (const auto& [object, n] : on_object) shared_models[object].push_back(o.id);
    }
    if (e.object) {
      e.group_purity = static_cast<double>(top_count) / static_cast<double>(e.pure_candidates);
      e.object_in_gt = objects.at(*e.object).in_gt;
    }
    if (!Passes(e.candidate_purity, options.model_candidate_purity)) {
      e.reason = absl::StrFormat("candidate purity %.3f <= %.3f (%d of %d candidates pure)",
                                 e.candidate_purity, options.model_candidate_purity,
                                 e.pure_candidates, e.cluster_size);
    } else if (!(e.group_purity >= options.group_purity)) {
      e.reason = absl::StrFormat("group purity %.3f < %.3f (%d objects among its pure candidates)",
                                 e.group_purity, options.group_purity, on_object.size());
    } else if (!Passes(e.coverage, options.coverage)) {
      e.reason = absl::StrFormat("3D purity: covers %.3f <= %.3f of object %d's visible surface",
                                 e.coverage, options.coverage, *e.object);
    } else {
      e.category = e.object_in_gt ? ModelCategory::kCorrect : ModelCategory::kValid;
      passing_models[*e.object].push_back(o.id);
    }
    switch (e.category) {
      case ModelCategory::kCorrect: ++report.correct; break;
      case ModelCategory::kValid: ++report.valid; break;
      case ModelCategory::kInvalid: ++report.invalid; break;
    }
    report.group_purity += e.group_purity;
    report.per_model.push_back(std::move(e));
  }
  report.models = report.per_model.size();
  if (report.models > 0) report.group_purity /= static_cast<double>(report.models);

  // The per-object table.
  size_t segmented = 0;
  for (const auto& [id, a] : objects) {
    ObjectEvaluation row;
    row.id = id;
    row.name = a.name;
    row.in_gt = a.in_gt;
    row.listed = a.listed;
    row.max_frame_pixels = a.max_frame_pixels;
    row.visible_voxels = a.visible.size();
    row.passing_models = passing_models[id];
    row.shared_models = shared_models[id];
    row.best_coverage = best_coverage[id];
    row.best_candidate_cover = a.best_candidate_cover;
    const bool visible = a.max_frame_pixels >= static_cast<size_t>(options.min_visible_pixels);
    if (row.passing_models.size() >= 2) {
      row.status = ObjectStatus::kSplit;
    } else if (row.passing_models.size() == 1) {
      row.status = ObjectStatus::kFound;
    } else if (!row.shared_models.empty()) {
      row.status = ObjectStatus::kMerged;
    } else if (visible) {
      row.status = ObjectStatus::kMissed;
    } else {
      row.status = ObjectStatus::kNotVisible;
    }
    row.counts_for_recall = a.in_gt && (visible || !row.passing_models.empty());
    if (a.in_gt && (a.listed || !have_list)) ++report.gt_objects_listed;
    if (row.counts_for_recall) {
      ++report.gt_objects;
      if (Passes(row.best_candidate_cover, options.candidate_cover_share)) ++segmented;
    }
    report.per_object.push_back(std::move(row));
  }

  report.candidates = results.candidates.size();
  for (const auto& p : pure_object) report.pure_candidates += p.has_value();
  report.candidate_purity = report.candidates == 0 ? 0.0
                                                   : static_cast<double>(report.pure_candidates) /
                                                         static_cast<double>(report.candidates);
  report.candidate_recall = report.gt_objects == 0 ? 0.0
                                                   : static_cast<double>(segmented) /
                                                         static_cast<double>(report.gt_objects);

  report.pr_curve = PrCurve(report.per_model, report.gt_objects);
  report.avg_f1 = AverageF1(report.pr_curve);
  if (!report.pr_curve.empty()) {
    report.precision = report.pr_curve.front().precision;
    report.recall = report.pr_curve.front().recall;
  }
  for (const PrPoint& p : report.pr_curve) {
    if (p.recall > report.max_recall ||
        (p.recall == report.max_recall && p.precision > report.precision_at_max_recall)) {
      report.max_recall = p.recall;
      report.precision_at_max_recall = p.precision;
    }
    if (p.precision >= options.precision_level) {
      report.recall_at_precision = std::max(report.recall_at_precision, p.recall);
    }
  }
  return report;
}

nlohmann::json EvalReport::ToJson() const {
  nlohmann::json curve = nlohmann::json::array();
  for (const PrPoint& p : pr_curve) {
    curve.push_back({{"min_cluster_size", p.min_cluster_size},
                     {"precision", p.precision},
                     {"recall", p.recall},
                     {"f1", p.f1},
                     {"models", p.models},
                     {"correct", p.correct},
                     {"valid", p.valid},
                     {"unique_correct_objects", p.unique_correct_objects}});
  }
  nlohmann::json models_json = nlohmann::json::array();
  for (const ModelEvaluation& m : per_model) {
    models_json.push_back({{"id", m.model_id},
                           {"cluster_size", m.cluster_size},
                           {"pure_candidates", m.pure_candidates},
                           {"candidate_purity", m.candidate_purity},
                           {"object", m.object ? nlohmann::json(*m.object) : nlohmann::json(nullptr)},
                           {"group_purity", m.group_purity},
                           {"coverage", m.coverage},
                           {"object_in_gt", m.object_in_gt},
                           {"category", CategoryName(m.category)},
                           {"reason", m.reason}});
  }
  nlohmann::json objects_json = nlohmann::json::array();
  for (const ObjectEvaluation& o : per_object) {
    objects_json.push_back({{"id", o.id},
                            {"name", o.name},
                            {"in_gt", o.in_gt},
                            {"listed", o.listed},
                            {"status", StatusName(o.status)},
                            {"counts_for_recall", o.counts_for_recall},
                            {"max_frame_pixels", o.max_frame_pixels},
                            {"visible_voxels", o.visible_voxels},
                            {"passing_models", o.passing_models},
                            {"shared_models", o.shared_models},
                            {"best_coverage", o.best_coverage},
                            {"best_candidate_cover", o.best_candidate_cover}});
  }
  return nlohmann::json{{"precision", precision},
                        {"recall", recall},
                        {"avg_f1", avg_f1},
                        {"max_recall", max_recall},
                        {"precision_at_max_recall", precision_at_max_recall},
                        {"recall_at_precision", recall_at_precision},
                        {"models", models},
                        {"correct", correct},
                        {"valid", valid},
                        {"invalid", invalid},
                        {"gt_objects", gt_objects},
                        {"gt_objects_listed", gt_objects_listed},
                        {"candidates", candidates},
                        {"pure_candidates", pure_candidates},
                        {"candidate_purity", candidate_purity},
                        {"group_purity", group_purity},
                        {"candidate_recall", candidate_recall},
                        {"frames_read", frames_read},
                        {"kept_frames", kept_frames},
                        {"pr_curve", curve},
                        {"per_model", models_json},
                        {"per_object", objects_json},
                        {"options", options}};
}

std::string EvalReport::Summary() const {
  std::string out;
  absl::StrAppendFormat(&out, "%d models: %d correct, %d valid, %d invalid\n", models, correct,
                        valid, invalid);
  absl::StrAppendFormat(&out, "precision %.3f   recall %.3f (%d unique correct of %d ground-truth objects)\n",
                        precision, recall,
                        pr_curve.empty() ? 0 : pr_curve.front().unique_correct_objects, gt_objects);
  absl::StrAppendFormat(&out, "average F1 %.3f   max recall %.3f at precision %.3f   recall at precision >= %.2f: %.3f\n",
                        avg_f1, max_recall, precision_at_max_recall, options.precision_level,
                        recall_at_precision);
  absl::StrAppendFormat(&out, "candidates %d: %.1f%% pure   mean group purity %.3f   candidate recall %.3f\n",
                        candidates, 100.0 * candidate_purity, group_purity, candidate_recall);
  absl::StrAppendFormat(&out, "frames read %d, kept frames evaluated %d\n", frames_read, kept_frames);
  if (!pr_curve.empty()) {
    absl::StrAppend(&out, "\nP-R curve (models with cluster size >= t):\n");
    absl::StrAppendFormat(&out, "%6s %7s %8s %6s %10s %7s %6s\n", "t", "models", "correct", "valid",
                          "precision", "recall", "F1");
    for (const PrPoint& p : pr_curve) {
      absl::StrAppendFormat(&out, "%6d %7d %8d %6d %10.3f %7.3f %6.3f\n", p.min_cluster_size,
                            p.models, p.correct, p.valid, p.precision, p.recall, p.f1);
    }
  }
  if (!per_object.empty()) {
    absl::StrAppend(&out, "\nGround-truth objects:\n");
    absl::StrAppendFormat(&out, "%6s  %-20s %-5s %-11s %-12s %8s %10s\n", "id", "name", "in_gt",
                          "status", "models", "coverage", "cand.cover");
    for (const ObjectEvaluation& o : per_object) {
      std::string ids;
      for (uint64_t m : o.passing_models.empty() ? o.shared_models : o.passing_models) {
        absl::StrAppend(&ids, ids.empty() ? "" : ",", m);
      }
      absl::StrAppendFormat(&out, "%6d  %-20s %-5s %-11s %-12s %8.3f %10.3f\n", o.id,
                            o.name.substr(0, 20), o.in_gt ? "yes" : "no", StatusName(o.status),
                            ids.empty() ? "-" : ids, o.best_coverage, o.best_candidate_cover);
    }
  }
  if (!per_model.empty()) {
    absl::StrAppend(&out, "\nModels:\n");
    absl::StrAppendFormat(&out, "%6s %5s %5s %6s %6s %8s %7s  %-8s %s\n", "id", "size", "pure",
                          "cand.", "group", "coverage", "object", "category", "reason");
    for (const ModelEvaluation& m : per_model) {
      absl::StrAppendFormat(&out, "%6d %5d %5d %6.3f %6.3f %8.3f %7s  %-8s %s\n", m.model_id,
                            m.cluster_size, m.pure_candidates, m.candidate_purity, m.group_purity,
                            m.coverage, m.object ? absl::StrCat(*m.object) : "-",
                            CategoryName(m.category), m.reason);
    }
  }
  return out;
}

}  // namespace lrod::eval
