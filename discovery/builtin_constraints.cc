// The built-in constraints: one registration line each (DESIGN.md §2).

#include "discovery/constraints/app.h"
#include "discovery/constraints/colocated.h"
#include "discovery/constraints/objectness.h"
#include "discovery/constraints/planar.h"
#include "discovery/constraints/sequencing.h"
#include "discovery/constraints/shape.h"
#include "discovery/constraints/shape3d.h"
#include "discovery/constraints/size.h"
#include "discovery/constraints/static.h"
#include "discovery/constraints/support.h"
#include "discovery/constraints/tables.h"
#include "discovery/registry.h"

namespace lrod::discovery {

void RegisterBuiltinConstraints(ConstraintRegistry& registry) {
  registry.Add<MotionConstraint>();
  registry.Add<SeqConstraint>();
  registry.Add<SupportConstraint>();
  registry.Add<TablesConstraint>();
  registry.Add<PlanarConstraint>();
  registry.Add<ObjectnessConstraint>();
  registry.Add<StaticConstraint>();
  registry.Add<ColocatedConstraint>();
  registry.Add<SizeConstraint>();
  registry.Add<ShapeConstraint>();
  registry.Add<AppConstraint>();
  registry.Add<Shape3dConstraint>();

  // The paper's Θvisual baseline (§VII-C): visual similarity only, no sequencing.
  (void)registry.RegisterAlias({"visual", "motion & app & shape3d",
                                "the paper's visual-similarity baseline, no sequencing (all pairs)"});
}

}  // namespace lrod::discovery
