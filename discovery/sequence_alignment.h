#pragma once
// Drift between visits, for the global step. Each sequence is placed in the world frame by the
// odometry, which drifts: a place revisited late in a stream is seen some centimetres away from
// where its first visit put it, and Θstatic (2 cm cells, one of slack) then keeps every revisit
// apart from its first visit. Simulated kitchen seed 3: all five partial models of the last
// sequence (a cereal box, a calendar, two tea boxes, a mug) lay up to 5 cm beside the models
// of their earlier visits, Θstatic 0-0.49 (BENCHMARKS.md, session 21).
//
// AlignSequences shifts each sequence, in order of sequence id, by the whole number of
// occupancy cells that lays the most of its partial models onto alike earlier ones:
//   - a pair is a model of the sequence and one of the 8 nearest earlier models alike in size
//     and colour (the global step's blocking) whose boxes lie within max_shift (plus Θstatic's
//     reach): the comparisons do not grow with the revisits of a place;
//   - each pair proposes the shift at the peak of its cell-offset votes (every cell of one
//     against every cell of the other, smoothed over Θstatic's tolerance), kept when Θstatic's
//     overlap after it exceeds min_overlap;
//   - a shift's support is the number of the sequence's models that some pair lays on an
//     earlier model with overlap above min_overlap after it; the most supported shift wins
//     (ties: the shortest, then the first in x, y, z order), and is taken when at least
//     min_agreeing models support it and more than support no shift;
//   - a shift moves further than Θstatic's tolerance along some axis: within its slack a shift
//     gains little, and with one-cell shifts a glass and the storage bin beside it ended in one
//     object (office, 10 minutes, BENCHMARKS.md, session 21).
// One look-alike proposes the shift to its twin; several models of one visit agree only on
// the drift. Earlier sequences are taken where their own shifts put them, so corrections
// chain along a stream. Deterministic: it depends only on the models and their order.

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "absl/status/status.h"
#include "discovery/candidate.h"

namespace lrod::discovery {

struct SequenceAlignmentOptions {
  // Largest shift looked for along each axis, metres. Default 0.2 (the simulated robots drift up
  // to about 10 cm in two minutes). 0 turns the alignment off. In [0, 1].
  double max_shift = 0.2;
  // Models of a sequence that must support its shift. Default 3. Must be >= 1.
  int min_agreeing = 3;
  // Θstatic's overlap a pair must exceed after the shift. Default 0.5 (Θglobal's p_min). In
  // [0, 1).
  double min_overlap = 0.5;

  absl::Status Validate() const;
};
void to_json(nlohmann::json& j, const SequenceAlignmentOptions& o);
void from_json(const nlohmann::json& j, SequenceAlignmentOptions& o);

// The shift of one sequence: cells of the occupancy grid, and how many of its models lie on
// earlier ones with it and without it.
struct SequenceShift {
  uint64_t sequence_id = 0;
  Eigen::Vector3i cells = Eigen::Vector3i::Zero();
  Eigen::Vector3f metres = Eigen::Vector3f::Zero();  // cells times the voxel size
  int supported = 0;
  int supported_unshifted = 0;
};
// The shift (metres) of `sequence_id` among `shifts`; zero when it is not among them.
Eigen::Vector3f ShiftOfSequence(std::span<const SequenceShift> shifts, uint64_t sequence_id);
// Moves a model's points by `metres`.
void ShiftPoints(const Eigen::Vector3f& metres, std::vector<Eigen::Vector3f>& points);

// The shifts of the sequences of `nodes` (partial-model descriptors whose features hold
// occupancy at `voxel_size` metres, bounds and num_points), only those that are not zero, in
// ascending sequence id. `tolerance_voxels` is Θstatic's. `alike(a, b)` tells whether nodes a and
// b (indices) may be one object by size and colour.
std::vector<SequenceShift> AlignSequences(std::span<const Candidate> nodes, float voxel_size,
                                          int tolerance_voxels, const SequenceAlignmentOptions& options,
                                          const std::function<bool(uint32_t, uint32_t)>& alike);

// Moves everything in `features` that lies in the world frame by `cells` cells of `voxel_size`:
// occupancy keys (of that voxel size), bounds, centroid, trimmed box, FPFH centres.
void ShiftWorldFeatures(const Eigen::Vector3i& cells, float voxel_size, CandidateFeatures& features);

}  // namespace lrod::discovery
