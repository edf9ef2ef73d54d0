#include "discovery/constraints/shape3d.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <utility>
#include <vector>


#include "absl/strings/str_cat.h"
#include "discovery/constraints/options_json.h"
#include "discovery/features.h"

namespace lrod::discovery {
namespace {

using Descriptor = std::array<float, 33>;

const FpfhSet& FpfhOf(const Candidate& c, float voxel_size, FpfhSet& scratch) {
  if (const FpfhSet* cached = CachedFpfh(c.features, voxel_size)) return *cached;
  std::vector<Eigen::Vector3f> points;
  scratch = ComputeFpfh(WorldPoints(c, points), c.pose.translation().cast<float>(),
                        FpfhOptions::ForVoxelSize(voxel_size));
  return scratch;
}

// The descriptors one side of a comparison uses: at most `max` of them, evenly spread over the
// set's (spatially sorted) order. Alongside, each descriptor padded to 36 floats (SIMD) and its
// bins' square roots as a row of `roots`, with their squared norm, for the Hellinger bound below.
using Padded = Eigen::Array<float, 36, 1>;
using RootRows = Eigen::Matrix<float, Eigen::Dynamic, 36, Eigen::RowMajor>;
struct Prepared {
  std::vector<const Descriptor*> descriptors;
  std::vector<Eigen::Vector3f> centres;  // empty when the set has no centres
  std::vector<Padded, Eigen::aligned_allocator<Padded>> padded;
  RootRows roots;
  Eigen::VectorXf root_norms;  // squared norm of each row of roots
};

Prepared Prepare(const FpfhSet& set, size_t max) {
  const size_t n = set.descriptors.size();
  const size_t take = (max == 0 || n <= max) ? n : max;
  const bool with_centres = set.centres.size() == n;
  Prepared p;
  p.descriptors.reserve(take);
  p.padded.reserve(take);
  p.roots.setZero(static_cast<Eigen::Index>(take), 36);
  for (size_t k = 0; k < take; ++k) {
    const size_t i = take == n ? k : k * n / take;
    const Descriptor& d = set.descriptors[i];
    p.descriptors.push_back(&d);
    if (with_centres) p.centres.push_back(set.centres[i]);
    Padded padded = Padded::Zero();
    for (int b = 0; b < 33; ++b) {
      padded[b] = d[b];
      p.roots(static_cast<Eigen::Index>(k), b) = std::sqrt(std::max(d[b], 0.0f));
    }
    p.padded.push_back(padded);
  }
  p.root_norms = p.roots.rowwise().squaredNorm();
  return p;
}

// ChiSquaredDistance (features.h, in double) in float, four bins at a time: within a few 1e-7
// of it (33 terms in [0, 1], each with a float's relative rounding), used to find the few
// candidates for the nearest that ChiSquaredDistance then decides.
float FastChiSquared(const Padded& a, const Padded& b) {
  const Padded s = a + b;
  const Padded d = a - b;
  return 0.5f * (s > 0.0f).select(d.square() / s, 0.0f).sum();
}

// Squared Hellinger distances H^2 = Σ(√a-√b)^2 = |√a|^2 + |√b|^2 - 2 √a·√b of every descriptor
// of `a` (rows) to every descriptor of `b` (columns), row-major, computed as one matrix product,
// with the first nearest column of each row and the first nearest row of each column. The
// expansion rounds differently from the direct sum (about 1e-6 here): the bounds below allow
// for it.
struct HellingerMatrix {
  HellingerMatrix(const Prepared& a, const Prepared& b)
      : rows(a.descriptors.size()), columns(b.descriptors.size()), row_nearest(rows, 0),
        column_nearest(columns, 0) {
    h.noalias() = -2.0f * a.roots * b.roots.transpose();
    h.colwise() += a.root_norms;
    h.rowwise() += b.root_norms.transpose();
    for (size_t i = 0; i < rows; ++i) {
      for (size_t j = 0; j < columns; ++j) {
        const float v = at(i, j);
        if (v < at(i, row_nearest[i])) row_nearest[i] = j;
        if (v < at(column_nearest[j], j)) column_nearest[j] = i;
      }
    }
  }
  float at(size_t i, size_t j) const {
    return h(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
  }
  size_t rows, columns;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> h;
  std::vector<size_t> row_nearest, column_nearest;
};

// FastChiSquared of descriptor pairs (row of `a`, column of `b`), each computed once: the
// chi-squared distance is symmetric, so both directions of a comparison share them.
class FastChiSquaredCache {
 public:
  FastChiSquaredCache(const Prepared& a, const Prepared& b)
      : a_(a), b_(b), columns_(b.padded.size()), values_(a.padded.size() * columns_, -1.0f) {}
  float operator()(size_t row, size_t column) {
    float& v = values_[row * columns_ + column];
    if (v < 0.0f) v = FastChiSquared(a_.padded[row], b_.padded[column]);
    return v;
  }

 private:
  const Prepared& a_;
  const Prepared& b_;
  size_t columns_;
  std::vector<float> values_;  // -1: not computed yet
};

// Mean over `from` of the chi-squared distance to its nearest descriptor in `to`, exact: the
// same double as taking ChiSquaredDistance to every descriptor of `to`. Each chi-squared term
// 0.5 (a-b)^2/(a+b) equals 0.5 (√a-√b)^2 (√a+√b)^2/(a+b), and the last factor lies in [1, 2],
// so H^2/2 <= chi2 <= H^2 (HellingerMatrix; cheap: no division). Per descriptor:
//  1. the float chi-squared of the nearest in H^2 (nearest[i]) is a first bound `best`;
//  2. only descriptors with H^2 < 2 best + kSlack can beat it; each gets the float distance,
//     which tightens `best`;
//  3. the descriptors whose float distance lies within kTie of the smallest get the exact
//     distance, and the smallest of those is the answer.
// kSlack and kTie exceed the float errors of H^2 and of the float distance (a few 1e-6) many
// times over, so neither step drops the true nearest. The bounds assume what ComputeFpfh makes:
// bins >= 0 summing to 1. hellinger(i, j) and fast(i, j) are H^2 and FastChiSquared of from's
// i and to's j.
template <typename Hellinger, typename Fast>
double MeanNearestInDescriptorSpace(const Prepared& from, const Prepared& to,
                                    const std::vector<size_t>& nearest, Hellinger hellinger,
                                    Fast fast) {
  constexpr float kSlack = 1e-4f;
  constexpr float kTie = 1e-4f;
  std::vector<std::pair<float, size_t>> close;  // (float distance, index in `to`)
  double total = 0.0;
  for (size_t i = 0; i < from.descriptors.size(); ++i) {
    close.clear();
    float best = fast(i, nearest[i]);
    close.emplace_back(best, nearest[i]);
    for (size_t j = 0; j < to.descriptors.size(); ++j) {
      if (j == nearest[i] || hellinger(i, j) >= 2.0f * best + kSlack) continue;
      const float d = fast(i, j);
      if (d > best + kTie) continue;
      close.emplace_back(d, j);
      best = std::min(best, d);
    }
    double exact = std::numeric_limits<double>::infinity();
    for (const auto& [d, j] : close) {
      if (d <= best + kTie) exact = std::min(exact, ChiSquaredDistance(*from.descriptors[i], *to.descriptors[j]));
    }
    total += exact;
  }
  return total / static_cast<double>(from.descriptors.size());
}

// Mean over `from` of the chi-squared distance to the descriptor of the nearest centre of `to`
// (ties: the first in order).
double MeanNearestInSpace(const Prepared& from, const Prepared& to) {
  double total = 0.0;
  for (size_t i = 0; i < from.descriptors.size(); ++i) {
    size_t nearest = 0;
    float nearest_distance = std::numeric_limits<float>::infinity();
    for (size_t j = 0; j < to.centres.size(); ++j) {
      const float d = (from.centres[i] - to.centres[j]).squaredNorm();
      if (d < nearest_distance) {
        nearest_distance = d;
        nearest = j;
      }
    }
    total += ChiSquaredDistance(*from.descriptors[i], *to.descriptors[nearest]);
  }
  return total / static_cast<double>(from.descriptors.size());
}

}  // namespace

absl::Status Shape3dConstraint::Options::Validate() const {
  if (!(voxel_size > 0.0f && voxel_size <= 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("voxel_size must lie in (0, 1] metres, got ", voxel_size));
  }
  if (max_descriptors < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_descriptors must be >= 0 (0 = all), got ", max_descriptors));
  }
  if (!(min_similarity >= 0.0f && min_similarity < 1.0f)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_similarity must lie in [0, 1), got ", min_similarity));
  }
  return absl::OkStatus();
}

void to_json(nlohmann::json& j, const Shape3dConstraint::Options& o) {
  j = {{"voxel_size", o.voxel_size},
       {"neighbour", o.neighbour == Shape3dConstraint::Neighbour::kDescriptor ? "descriptor" : "space"},
       {"max_descriptors", o.max_descriptors},
       {"min_similarity", o.min_similarity}};
}

void from_json(const nlohmann::json& j, Shape3dConstraint::Options& o) {
  CheckOptionFields(j, {"voxel_size", "neighbour", "max_descriptors", "min_similarity"});
  const Shape3dConstraint::Options d;
  o.voxel_size = j.value("voxel_size", d.voxel_size);
  const std::string neighbour = j.value("neighbour", std::string("descriptor"));
  if (neighbour == "descriptor") {
    o.neighbour = Shape3dConstraint::Neighbour::kDescriptor;
  } else if (neighbour == "space") {
    o.neighbour = Shape3dConstraint::Neighbour::kSpace;
  } else {
    throw nlohmann::json::other_error::create(
        501, "neighbour must be \"descriptor\" or \"space\", got \"" + neighbour + "\"", &j);
  }
  o.max_descriptors = j.value("max_descriptors", d.max_descriptors);
  o.min_similarity = j.value("min_similarity", d.min_similarity);
}

absl::StatusOr<std::unique_ptr<Constraint>> Shape3dConstraint::Create(const Options& options) {
  if (absl::Status s = options.Validate(); !s.ok()) return s;
  return std::make_unique<Shape3dConstraint>(options);
}

double Shape3dConstraint::EdgeProbability(const Candidate& a, const Candidate& b) const {
  FpfhSet scratch_a, scratch_b;
  const FpfhSet& fa = FpfhOf(a, options_.voxel_size, scratch_a);
  const FpfhSet& fb = FpfhOf(b, options_.voxel_size, scratch_b);
  if (fa.empty() || fb.empty()) return 0.0;
  const Prepared pa = Prepare(fa, static_cast<size_t>(options_.max_descriptors));
  const Prepared pb = Prepare(fb, static_cast<size_t>(options_.max_descriptors));
  double forward = 0.0, backward = 0.0;
  if (options_.neighbour == Neighbour::kDescriptor) {
    const HellingerMatrix m(pa, pb);
    FastChiSquaredCache fast(pa, pb);
    forward = MeanNearestInDescriptorSpace(
        pa, pb, m.row_nearest, [&](size_t i, size_t j) { return m.at(i, j); },
        [&](size_t i, size_t j) { return fast(i, j); });
    backward = MeanNearestInDescriptorSpace(
        pb, pa, m.column_nearest, [&](size_t i, size_t j) { return m.at(j, i); },
        [&](size_t i, size_t j) { return fast(j, i); });
  } else {
    // Centres are parallel to descriptors in every set ComputeFpfh makes; a set built otherwise
    // cannot be matched in space.
    if (pa.centres.size() != pa.descriptors.size() || pb.centres.size() != pb.descriptors.size()) {
      return 0.0;
    }
    forward = MeanNearestInSpace(pa, pb);
    backward = MeanNearestInSpace(pb, pa);
  }
  const double s = std::clamp(1.0 - 0.5 * (forward + backward), 0.0, 1.0);
  return s > options_.min_similarity ? s : 0.0;
}

}  // namespace lrod::discovery
