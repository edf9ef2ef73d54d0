#pragma once
// A constraint Θ = (Θn, Θe) (paper §II-B, §IV-A): a measurable yes/no question about a candidate
// (node part) or a pair of candidates (edge part), answered with the probability p of "yes".
// A constraint that has no node (edge) part answers p = 1 there.

#include <optional>
#include <string_view>

#include "discovery/candidate.h"

namespace lrod::discovery {

enum class ConstraintKind { kNode, kEdge, kBoth };

std::string_view KindName(ConstraintKind kind);  // "node", "edge", "both"
inline bool HasNodePart(ConstraintKind k) { return k != ConstraintKind::kEdge; }
inline bool HasEdgePart(ConstraintKind k) { return k != ConstraintKind::kNode; }

class Constraint {
 public:
  virtual ~Constraint() = default;
  virtual ConstraintKind kind() const = 0;
  // P(Θn(h) = 1). Called only when kind() has a node part. Must be thread-safe (const, no state).
  virtual double NodeProbability(const Candidate& h) const;
  // P(Θe(hi, hj) = 1). Called only when kind() has an edge part. Must be symmetric and thread-safe.
  virtual double EdgeProbability(const Candidate& hi, const Candidate& hj) const;
  // A distance r, metres, such that the edge part is 0 for every pair whose world-frame point
  // boxes are further apart than r along some axis (Θstatic: nothing overlaps that far apart);
  // none when there is no such bound (the default). The global step's blocking uses it to
  // never pair what cannot pass.
  virtual std::optional<double> EdgeReach() const { return std::nullopt; }
};

}  // namespace lrod::discovery
