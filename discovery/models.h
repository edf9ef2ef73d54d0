#pragma once
// 3D models from candidates (paper §III steps 3 and 6): a partial model merges the candidates of
// one local cluster; an object model aligns and merges the partial models of one global cluster.

#include <array>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "discovery/candidate.h"

namespace lrod::discovery {

struct ModelOptions {
  // Edge of the voxel grid on which merged points are kept, metres. Default 0.003 (3 mm, the
  // resolution of the global step's descriptors).
  float voxel_size = 0.003f;
  // Refine each member's odometry alignment with point-to-point ICP. Default true.
  bool icp_refine = true;
  // ICP iterations per alignment. Default 10: odometry starts it close, and ICP dominated the
  // local step's time at 20 (BENCHMARKS.md).
  int icp_max_iterations = 10;
  // Largest point distance ICP pairs, metres. Default 0.02: odometry is already within a couple
  // of centimetres inside a sequence.
  float icp_max_correspondence = 0.02f;
  // Points of the moving cloud handed to ICP (evenly subsampled; the fixed cloud gets 8x as
  // many); bounds its cost. Default 300.
  int icp_max_points = 300;
  // An ICP correction that moves points further than this (metres) or ends with fewer than
  // `icp_min_inlier_ratio` of the points paired is discarded and the odometry kept. Defaults
  // 0.05 and 0.3.
  float icp_max_correction = 0.05f;
  float icp_min_inlier_ratio = 0.3f;
  // Statistical outlier removal on object models: neighbours and standard-deviation factor.
  // Defaults 12 and 2.0; 0 neighbours disables it.
  int outlier_neighbours = 12;
  float outlier_stddev = 2.0f;
  // A partial model keeps a member's points only in the 2 cm cells that at least this many of
  // its members occupy, once it has more members than that: what one or two impure candidates
  // alone bring (a piece of the wall behind) stays out. Default 3 (BENCHMARKS.md, session 16);
  // 0 or 1 keeps every point. Object models (MergeModels) are not filtered.
  int min_cell_support = 3;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const ModelOptions& o);
void from_json(const nlohmann::json& j, ModelOptions& o);

// A coloured point cloud in the world frame.
struct PointModel {
  std::vector<Eigen::Vector3f> points;
  std::vector<std::array<uint8_t, 3>> colors;  // RGB, parallel to points
  size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
};

// Merges the world-frame points of `members` (one local cluster) into one model on the voxel
// grid, colours averaged per voxel. With icp_refine, each member is first aligned onto the
// member with the most points, starting from its odometry placement.
PointModel MergeCandidates(std::span<const Candidate* const> members, const ModelOptions& options);

// Aligns `parts` (partial models of one object, possibly from different visits) onto the
// largest: centroids first, then ICP; merges them on the voxel grid and removes outliers.
PointModel MergeModels(std::span<const PointModel* const> parts, const ModelOptions& options);

// MergeModels one part at a time, for a caller that reads the parts from storage: it holds the
// reference, the part being added and the grid, never every part at once. Adding the parts in
// MergeModels' order, the reference among them where it falls, gives MergeModels' floats.
class ModelMerger {
 public:
  // `reference` is the part the others are aligned onto (MergeModels takes the one with the
  // most points, the first of equals); it must outlive the merger.
  ModelMerger(const PointModel& reference, const ModelOptions& options);
  ~ModelMerger();
  ModelMerger(const ModelMerger&) = delete;
  ModelMerger& operator=(const ModelMerger&) = delete;

  // Adds the reference itself, as it stands.
  void AddReference();
  // Shifts `part` onto the reference's centroid, refines that with ICP, and adds it.
  void Add(const PointModel& part);
  // The merged model with outliers removed. Call once, last.
  PointModel Finish();

 private:
  struct State;  // the grid and ICP (PCL stays out of this header)
  std::unique_ptr<State> state_;
};

// PCL prints ICP runs that paired too few points as errors on stderr ("Not enough
// correspondences found"); MergeCandidates and MergeModels handle them (the odometry or centroid
// placement is kept). Processes that build models call this once, so that users do not see
// them. It sets PCL's process-wide console level.
void SilencePclConsole();

// A candidate-shaped view of a model, so that the global step's constraints (size, shape, app,
// shape3d) can compare models: points_world and colors set (no camera-frame points: a model
// has no single camera), everything else default.
Candidate ModelAsCandidate(const PointModel& model, uint64_t id);

}  // namespace lrod::discovery
