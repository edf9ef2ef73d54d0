#include "discovery/constraints/objectness.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "discovery/candidate.h"
#include "discovery/registry.h"

namespace lrod::discovery {
namespace {

using ::testing::HasSubstr;

Candidate WithObjectness(float s) {
  Candidate c;
  c.objectness = s;
  return c;
}

TEST(ObjectnessConstraint, KeepsWhatScoresAboveTheThreshold) {
  const ObjectnessConstraint objectness{ObjectnessConstraint::Options{}};
  EXPECT_EQ(objectness.NodeProbability(WithObjectness(0.95f)), 1.0);
  EXPECT_EQ(objectness.NodeProbability(WithObjectness(0.61f)), 1.0);
  EXPECT_EQ(objectness.NodeProbability(WithObjectness(0.6f)), 0.0);  // at the threshold: out
  EXPECT_EQ(objectness.NodeProbability(WithObjectness(0.5f)), 0.0);  // a patch cut by colour
  EXPECT_EQ(objectness.NodeProbability(WithObjectness(0.0f)), 0.0);
  ObjectnessConstraint::Options lax;
  lax.min_objectness = 0.0f;
  EXPECT_EQ(ObjectnessConstraint{lax}.NodeProbability(WithObjectness(0.01f)), 1.0);
}

TEST(ObjectnessConstraint, OptionsAreValidatedAndRegistered) {
  ObjectnessConstraint::Options o;
  o.min_objectness = 1.0f;
  EXPECT_THAT(std::string(ObjectnessConstraint::Create(o).status().message()),
              HasSubstr("min_objectness must lie in [0, 1), got 1"));
  const ConstraintInfo* info = ConstraintRegistry::Builtin().Find("objectness");
  ASSERT_NE(info, nullptr);
  EXPECT_EQ(info->kind, ConstraintKind::kNode);
  auto bound = info->factory({{"min_objectness", 0.8}});
  ASSERT_TRUE(bound.ok()) << bound.status();
  EXPECT_EQ((*bound)->NodeProbability(WithObjectness(0.7f)), 0.0);
  EXPECT_FALSE(info->factory({{"min_objectnes", 0.8}}).ok());
}

}  // namespace
}  // namespace lrod::discovery
