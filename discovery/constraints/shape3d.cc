#include "discovery/constraints/shape3d.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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
    std::copy(d.begin(), d.end(), padded.data());
    p.roots.row(static_cast<Eigen::Index>(k)) = padded.max(0.0f).sqrt().matrix().transpose();
    p.padded.push_back(padded);
  }
  p.root_norms = p.roots.rowwise().squaredNorm();
  return p;
}

// ChiSquaredDistance (features.h, in double) in float, used to find the few candidates for the
// nearest that ChiSquaredDistance then decides. With SSE, four bins at a time and 1 / (a + b)
// from the reciprocal estimate and one Newton step (relative error about 1e-7, no division);
// bins whose sum is below 1e-30 are skipped (the estimate of a denormal's reciprocal is not
// finite). Either way within about 1e-6 of the double: 33 terms in [0, 1], each off by a few
// 1e-7 of its value.
float FastChiSquared(const Padded& a, const Padded& b) {
#if defined(__SSE2__)
  const __m128 tiny = _mm_set1_ps(1e-30f), two = _mm_set1_ps(2.0f);
  __m128 total = _mm_setzero_ps();
  for (int k = 0; k < 36; k += 4) {
    const __m128 x = _mm_loadu_ps(a.data() + k), y = _mm_loadu_ps(b.data() + k);
    const __m128 sum = _mm_add_ps(x, y), difference = _mm_sub_ps(x, y);
    __m128 inverse = _mm_rcp_ps(sum);
    inverse = _mm_mul_ps(inverse, _mm_sub_ps(two, _mm_mul_ps(sum, inverse)));
    const __m128 term = _mm_mul_ps(_mm_mul_ps(difference, difference), inverse);
    total = _mm_add_ps(total, _mm_and_ps(_mm_cmpgt_ps(sum, tiny), term));
  }
  alignas(16) float lanes[4];
  _mm_store_ps(lanes, total);
  return 0.5f * ((lanes[0] + lanes[1]) + (lanes[2] + lanes[3]));
#else
  const Padded s = a + b;
  const Padded d = a - b;
  return 0.5f * (s > 1e-30f).select(d.square() / s, 0.0f).sum();
#endif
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
    ht = h.transpose();
    // The smallest so far of each column, kept apart so that the inner loop runs over
    // contiguous rows; strict < keeps the first nearest.
    std::vector<float> column_min(h.data(), h.data() + columns);
    for (size_t i = 0; i < rows; ++i) {
      const float* row = Row(i);
      float row_min = row[0];
      size_t nearest = 0;
      for (size_t j = 0; j < columns; ++j) {
        const float v = row[j];
        if (v < row_min) {
          row_min = v;
          nearest = j;
        }
        if (v < column_min[j]) {
          column_min[j] = v;
          column_nearest[j] = i;
        }
      }
      row_nearest[i] = nearest;
    }
  }
  // H^2 of a's descriptor i to each of b's, and of b's descriptor j to each of a's.
  const float* Row(size_t i) const { return h.data() + i * columns; }
  const float* Column(size_t j) const { return ht.data() + j * rows; }
  size_t rows, columns;
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> h, ht;
  std::vector<size_t> row_nearest, column_nearest;
};

// FastChiSquared of descriptor pairs (row of `a`, column of `b`), each computed once: the
// chi-squared distance is symmetric, so both directions of a comparison share them.
class FastChiSquaredCache {
 public:
  FastChiSquaredCache(const Prepared& a, const Prepared& b)
      : a_(a), b_(b), columns_(b.padded.size()),
        values_(new float[a.padded.size() * columns_]),
        computed_((a.padded.size() * columns_ + 63) / 64, 0) {}
  float operator()(size_t row, size_t column) {
    const size_t k = row * columns_ + column;
    uint64_t& word = computed_[k >> 6];
    const uint64_t bit = uint64_t{1} << (k & 63);
    if ((word & bit) == 0) {
      values_[k] = FastChiSquared(a_.padded[row], b_.padded[column]);
      word |= bit;
    }
    return values_[k];
  }

 private:
  const Prepared& a_;
  const Prepared& b_;
  size_t columns_;
  std::unique_ptr<float[]> values_;  // valid where computed_ has the bit
  std::vector<uint64_t> computed_;   // one bit per (row, column)
};

// Calls visit(j), in ascending order, for each j < count with values[j] < reach. `visit` may
// lower `reach`; later j are then tested against the lower value. Most values lie above reach:
// with SSE, eight are compared at once and skipped together.
template <typename Visit>
void ForEachBelow(const float* values, size_t count, const float& reach, Visit visit) {
  size_t j = 0;
#if defined(__SSE2__)
  for (; j + 8 <= count; j += 8) {
    const __m128 limit = _mm_set1_ps(reach);
    unsigned below = static_cast<unsigned>(_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(values + j), limit))) |
                     static_cast<unsigned>(_mm_movemask_ps(_mm_cmplt_ps(_mm_loadu_ps(values + j + 4), limit))) << 4;
    while (below != 0) {
      const size_t k = j + static_cast<size_t>(__builtin_ctz(below));
      below &= below - 1;
      if (values[k] < reach) visit(k);
    }
  }
#endif
  for (; j < count; ++j) {
    if (values[j] < reach) visit(j);
  }
}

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
// bins >= 0 summing to 1. hellinger_row(i)[j] and fast(i, j) are H^2 and FastChiSquared of
// from's i and to's j.
template <typename HellingerRow, typename Fast>
double MeanNearestInDescriptorSpace(const Prepared& from, const Prepared& to,
                                    const std::vector<size_t>& nearest,
                                    HellingerRow hellinger_row, Fast fast) {
  constexpr float kSlack = 1e-4f;
  constexpr float kTie = 1e-4f;
  std::vector<std::pair<float, size_t>> close;  // (float distance, index in `to`)
  const size_t count = to.descriptors.size();
  double total = 0.0;
  for (size_t i = 0; i < from.descriptors.size(); ++i) {
    const float* hellinger = hellinger_row(i);
    const size_t first = nearest[i];
    close.clear();
    float best = fast(i, first);
    float reach = 2.0f * best + kSlack;  // H^2 from which no descriptor can beat `best`
    close.emplace_back(best, first);
    ForEachBelow(hellinger, count, reach, [&](size_t j) {
      if (j == first) return;
      const float d = fast(i, j);
      if (d > best + kTie) return;
      close.emplace_back(d, j);
      if (d < best) {
        best = d;
        reach = 2.0f * best + kSlack;
      }
    });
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
        pa, pb, m.row_nearest, [&](size_t i) { return m.Row(i); },
        [&](size_t i, size_t j) { return fast(i, j); });
    backward = MeanNearestInDescriptorSpace(
        pb, pa, m.column_nearest, [&](size_t j) { return m.Column(j); },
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
