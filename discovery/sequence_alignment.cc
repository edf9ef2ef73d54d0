#include "discovery/sequence_alignment.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "discovery/constraints/options_json.h"
#include "discovery/features.h"

namespace lrod::discovery {

absl::Status SequenceAlignmentOptions::Validate() const {
  if (!(max_shift >= 0.0 && max_shift <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("global.sequence_alignment.max_shift must lie in [0, 1] metres, got ", max_shift));
  }
  if (min_agreeing < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("global.sequence_alignment.min_agreeing must be >= 1, got ", min_agreeing));
  }
  if (!(min_overlap >= 0.0 && min_overlap < 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("global.sequence_alignment.min_overlap must lie in [0, 1), got ", min_overlap));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const SequenceAlignmentOptions& o) {
  j = {{"max_shift", o.max_shift}, {"min_agreeing", o.min_agreeing}, {"min_overlap", o.min_overlap}};
}

void from_json(const nlohmann::json& j, SequenceAlignmentOptions& o) {
  CheckOptionFields(j, {"max_shift", "min_agreeing", "min_overlap"});
  o.max_shift = j.value("max_shift", o.max_shift);
  o.min_agreeing = j.value("min_agreeing", o.min_agreeing);
  o.min_overlap = j.value("min_overlap", o.min_overlap);
}

void ShiftWorldFeatures(const Eigen::Vector3i& cells, float voxel_size, CandidateFeatures& f) {
  if (cells.isZero()) return;
  const Eigen::Vector3f metres = cells.cast<float>() * voxel_size;
  if (f.occupancy.voxel_size == voxel_size) ShiftOccupancyKeys(cells, f.occupancy.keys);
  if (f.num_points > 0) {
    f.bounds_lo += metres;
    f.bounds_hi += metres;
  }
  f.centroid_world += metres;
  if (f.trimmed_box_valid) {
    f.trimmed_lo += metres;
    f.trimmed_hi += metres;
  }
  for (FpfhSet* set : {&f.fpfh_1cm, &f.fpfh_3mm}) {
    for (Eigen::Vector3f& c : set->centres) c += metres;
  }
}

Eigen::Vector3f ShiftOfSequence(std::span<const SequenceShift> shifts, uint64_t sequence_id) {
  for (const SequenceShift& s : shifts) {
    if (s.sequence_id == sequence_id) return s.metres;
  }
  return Eigen::Vector3f::Zero();
}

void ShiftPoints(const Eigen::Vector3f& metres, std::vector<Eigen::Vector3f>& points) {
  if (metres.isZero()) return;
  for (Eigen::Vector3f& p : points) p += metres;
}

namespace {

using Cell = Eigen::Vector3i;

// Shifts ordered by length, then x, y, z: the tie-break of AlignSequences.
bool ShorterShift(const Cell& a, const Cell& b) {
  const int la = a.squaredNorm(), lb = b.squaredNorm();
  if (la != lb) return la < lb;
  return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
}

// Earlier models each model of a sequence is compared with.
constexpr size_t kMaxEarlierPerModel = 8;

struct Pair {
  uint32_t earlier;  // node index
  uint32_t later;    // node index, in the sequence being aligned
};

// Θstatic's overlap of `later` moved by `shift` against `earlier` moved by its sequence's shift.
double OverlapShifted(const std::vector<uint64_t>& earlier, const Cell& earlier_shift,
                      const std::vector<uint64_t>& later, const Cell& shift, int tolerance,
                      std::vector<uint64_t>& scratch) {
  scratch = later;
  ShiftOccupancyKeys(shift - earlier_shift, scratch);
  return OccupancyOverlap(earlier, scratch, tolerance);
}

// The peak of the cell offsets `earlier + earlier_shift - later` within `reach` cells, each
// offset's votes summed over its neighbours within `tolerance` cells (Θstatic's slack): the
// shift of `later` that lays the most of its cells onto `earlier`. Ties: ShorterShift.
std::optional<Cell> PeakShift(const std::vector<Cell>& earlier, const Cell& earlier_shift,
                              const std::vector<Cell>& later, int reach, int tolerance,
                              std::vector<int>& votes, std::vector<int>& touched) {
  const int side = 2 * reach + 1;
  auto index = [&](const Cell& o) { return ((o.x() + reach) * side + (o.y() + reach)) * side + (o.z() + reach); };
  votes.assign(static_cast<size_t>(side) * side * side, 0);
  touched.clear();
  for (const Cell& a : earlier) {
    const Cell base = a + earlier_shift;
    for (const Cell& b : later) {
      const Cell o = base - b;
      if (o.cwiseAbs().maxCoeff() > reach) continue;
      int& v = votes[index(o)];
      if (v++ == 0) touched.push_back(index(o));
    }
  }
  if (touched.empty()) return std::nullopt;
  std::optional<Cell> best;
  int best_votes = 0;
  for (const int t : touched) {
    const Cell o(t / (side * side) - reach, (t / side) % side - reach, t % side - reach);
    int sum = 0;
    for (int dx = -tolerance; dx <= tolerance; ++dx) {
      for (int dy = -tolerance; dy <= tolerance; ++dy) {
        for (int dz = -tolerance; dz <= tolerance; ++dz) {
          const Cell q = o + Cell(dx, dy, dz);
          if (q.cwiseAbs().maxCoeff() <= reach) sum += votes[index(q)];
        }
      }
    }
    if (sum > best_votes || (sum == best_votes && best.has_value() && ShorterShift(o, *best))) {
      best_votes = sum;
      best = o;
    }
  }
  return best;
}

}  // namespace

std::vector<SequenceShift> AlignSequences(std::span<const Candidate> nodes, float voxel_size,
                                          int tolerance_voxels, const SequenceAlignmentOptions& options,
                                          const std::function<bool(uint32_t, uint32_t)>& alike) {
  std::vector<SequenceShift> shifts;
  const int reach = static_cast<int>(std::floor(options.max_shift / voxel_size + 1e-6));
  if (reach < 1 || !(voxel_size > 0.0f)) return shifts;
  const int tolerance = std::clamp(tolerance_voxels, 0, 3);
  // Nodes that can be compared: occupancy at this voxel size and points.
  std::map<uint64_t, std::vector<uint32_t>> by_sequence;
  for (uint32_t i = 0; i < nodes.size(); ++i) {
    const CandidateFeatures& f = nodes[i].features;
    if (f.num_points == 0 || f.occupancy.voxel_size != voxel_size || f.occupancy.keys.empty()) continue;
    by_sequence[nodes[i].sequence_id].push_back(i);
  }
  std::vector<std::vector<Cell>> cells(nodes.size());
  for (const auto& [sequence, members] : by_sequence) {
    for (uint32_t i : members) {
      for (uint64_t key : nodes[i].features.occupancy.keys) cells[i].push_back(OccupancyCell(key));
    }
  }
  std::vector<Cell> shift_of(nodes.size(), Cell::Zero());
  std::vector<uint32_t> placed;  // nodes of earlier sequences
  // Boxes further apart than the largest shift plus Θstatic's reach cannot overlap after it.
  const float margin = static_cast<float>(reach + tolerance + 1) * voxel_size;
  std::vector<int> votes, touched;
  std::vector<uint64_t> scratch;
  for (const auto& [sequence, members] : by_sequence) {
    std::vector<Pair> pairs;
    std::vector<Cell> proposals = {Cell::Zero()};
    for (uint32_t b : members) {
      const CandidateFeatures& fb = nodes[b].features;
      // The earlier alike models within reach, nearest first (then by index): the few nearest
      // say where b's place lay, and the votes do not grow with the revisits of a place.
      std::vector<std::pair<float, uint32_t>> near;
      for (uint32_t a : placed) {
        const CandidateFeatures& fa = nodes[a].features;
        const Eigen::Vector3f moved = shift_of[a].cast<float>() * voxel_size;
        if (((fa.bounds_lo + moved).array() > (fb.bounds_hi.array() + margin)).any() ||
            (fb.bounds_lo.array() > (fa.bounds_hi + moved).array() + margin).any()) {
          continue;
        }
        if (!alike(a, b)) continue;
        near.emplace_back((fa.centroid_world + moved - fb.centroid_world).squaredNorm(), a);
      }
      std::sort(near.begin(), near.end());
      if (near.size() > kMaxEarlierPerModel) near.resize(kMaxEarlierPerModel);
      for (const auto& [distance, a] : near) {
        const CandidateFeatures& fa = nodes[a].features;
        const std::optional<Cell> peak = PeakShift(cells[a], shift_of[a], cells[b], reach, tolerance, votes, touched);
        if (!peak.has_value()) continue;
        if (OverlapShifted(fa.occupancy.keys, shift_of[a], fb.occupancy.keys, *peak, tolerance, scratch) <=
            options.min_overlap) {
          continue;
        }
        pairs.push_back({a, b});
        // Within Θstatic's slack no shift is needed.
        if (peak->cwiseAbs().maxCoeff() > tolerance) proposals.push_back(*peak);
      }
    }
    std::sort(proposals.begin(), proposals.end(), ShorterShift);
    proposals.erase(std::unique(proposals.begin(), proposals.end()), proposals.end());
    // Support of each proposal: the models of this sequence it lays on some earlier model.
    Cell best = Cell::Zero();
    int best_support = -1, unshifted_support = 0;
    for (const Cell& shift : proposals) {
      std::vector<uint32_t> supported;
      for (const Pair& p : pairs) {
        if (!supported.empty() && supported.back() == p.later) continue;  // pairs are grouped by later
        if (OverlapShifted(nodes[p.earlier].features.occupancy.keys, shift_of[p.earlier],
                           nodes[p.later].features.occupancy.keys, shift, tolerance, scratch) > options.min_overlap) {
          supported.push_back(p.later);
        }
      }
      const int support = static_cast<int>(supported.size());
      if (shift.isZero()) unshifted_support = support;
      if (support > best_support) {  // proposals are in ShorterShift order: ties keep the first
        best_support = support;
        best = shift;
      }
    }
    if (!best.isZero() && best_support >= options.min_agreeing && best_support > unshifted_support) {
      for (uint32_t i : members) shift_of[i] = best;
      shifts.push_back({sequence, best, best.cast<float>() * voxel_size, best_support, unshifted_support});
    }
    placed.insert(placed.end(), members.begin(), members.end());
  }
  return shifts;
}

}  // namespace lrod::discovery
