#include "discovery/constraints/shape3d.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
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
// set's (spatially sorted) order, with their square roots for the Hellinger bound below, padded
// to 36 floats for SIMD.
struct Prepared {
  std::vector<const Descriptor*> descriptors;
  std::vector<Eigen::Vector3f> centres;  // empty when the set has no centres
  std::vector<Eigen::Array<float, 36, 1>> roots;
};

Prepared Prepare(const FpfhSet& set, size_t max) {
  const size_t n = set.descriptors.size();
  const size_t take = (max == 0 || n <= max) ? n : max;
  const bool with_centres = set.centres.size() == n;
  Prepared p;
  p.descriptors.reserve(take);
  p.roots.reserve(take);
  for (size_t k = 0; k < take; ++k) {
    const size_t i = take == n ? k : k * n / take;
    const Descriptor& d = set.descriptors[i];
    p.descriptors.push_back(&d);
    if (with_centres) p.centres.push_back(set.centres[i]);
    Eigen::Array<float, 36, 1> root = Eigen::Array<float, 36, 1>::Zero();
    for (int b = 0; b < 33; ++b) root[b] = std::sqrt(std::max(d[b], 0.0f));
    p.roots.push_back(root);
  }
  return p;
}

// Chi-squared distance of two descriptors, abandoned (returning a value >= bound) as soon as
// the partial sum reaches `bound`. Each term is >= 0, so the partial sums only grow.
double BoundedChiSquared(const Descriptor& a, const Descriptor& b, double bound) {
  const double twice_bound = 2.0 * bound;
  double sum = 0.0;
  for (int k = 0; k < 33; ++k) {
    const double s = static_cast<double>(a[k]) + b[k];
    if (s > 0.0) {
      const double d = static_cast<double>(a[k]) - b[k];
      sum += d * d / s;
      if (sum >= twice_bound) return 0.5 * sum;
    }
  }
  return 0.5 * sum;
}

// Squared Hellinger distances H^2 = Σ(√a-√b)^2 of every descriptor of `a` (rows) to every
// descriptor of `b` (columns), row-major, with the first nearest column of each row and the
// first nearest row of each column. One matrix serves both directions of a comparison: (x-y)^2
// and (y-x)^2 are the same float, so it equals what each direction would compute.
struct HellingerMatrix {
  HellingerMatrix(const Prepared& a, const Prepared& b)
      : rows(a.roots.size()), columns(b.roots.size()), h(rows * columns),
        row_nearest(rows, 0), column_nearest(columns, 0) {
    for (size_t i = 0; i < rows; ++i) {
      float* row = &h[i * columns];
      for (size_t j = 0; j < columns; ++j) {
        row[j] = (a.roots[i] - b.roots[j]).square().sum();
        if (row[j] < row[row_nearest[i]]) row_nearest[i] = j;
        if (row[j] < h[column_nearest[j] * columns + j]) column_nearest[j] = i;
      }
    }
  }
  size_t rows, columns;
  std::vector<float> h;
  std::vector<size_t> row_nearest, column_nearest;
};

// Mean over `from` of the chi-squared distance to its nearest descriptor in `to`, exact. Each
// chi-squared term 0.5 (a-b)^2/(a+b) equals 0.5 (√a-√b)^2 (√a+√b)^2/(a+b), and the last factor
// lies in [1, 2], so H^2/2 <= chi2 <= H^2 with H^2 from HellingerMatrix (cheap: no division).
// The nearest in H^2 (nearest[i]) gives a first bound; only descriptors with H^2 < 2 x best can
// beat it, and only those get the chi-squared distance. hellinger(i, j) is H^2 of from's i and
// to's j.
template <typename Hellinger>
double MeanNearestInDescriptorSpace(const Prepared& from, const Prepared& to,
                                    const std::vector<size_t>& nearest, Hellinger hellinger) {
  double total = 0.0;
  for (size_t i = 0; i < from.descriptors.size(); ++i) {
    const Descriptor& a = *from.descriptors[i];
    double best = BoundedChiSquared(a, *to.descriptors[nearest[i]], std::numeric_limits<double>::infinity());
    for (size_t j = 0; j < to.roots.size(); ++j) {
      // The float H^2 carries rounding of ~1e-6; the margin keeps the pruning exact.
      if (j == nearest[i] || hellinger(i, j) >= 2.0 * best + 1e-5) continue;
      best = std::min(best, BoundedChiSquared(a, *to.descriptors[j], best));
    }
    total += best;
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
    forward = MeanNearestInDescriptorSpace(pa, pb, m.row_nearest,
                                           [&](size_t i, size_t j) { return m.h[i * m.columns + j]; });
    backward = MeanNearestInDescriptorSpace(pb, pa, m.column_nearest,
                                            [&](size_t i, size_t j) { return m.h[j * m.columns + i]; });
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
