// The safety layer over the edge link: it runs at the edge (its commands cross the link), and
// it knows no more than the controller it wraps: around an onboard controller its constraints
// are built from the other entities as that UAV last heard of them.

#include "base/rng.h"
#include "planners/reactive.h"
#include "safety/safety_layer.h"
#include "tests/core/test_world.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
#include <vector>

namespace vp::safety {
namespace {

using core::Vec3;

core::EpisodeState Composite(const core::EpisodeState& old, const core::EpisodeState& now, int uav) {
  core::EpisodeState c = old;
  c.link = core::EdgeLink{};
  c.uavs[uav] = now.uavs[uav];
  return c;
}

bool SameProblem(const ProjectionProblem& a, const ProjectionProblem& b) {
  if (a.constraints.size() != b.constraints.size()) return false;
  for (std::size_t k = 0; k < a.constraints.size(); ++k) {
    const CollisionConstraint& x = a.constraints[k];
    const CollisionConstraint& y = b.constraints[k];
    if (x.entity != y.entity || x.index != y.index || x.center != y.center ||
        x.velocity != y.velocity || x.threshold != y.threshold || x.normal != y.normal) {
      return false;
    }
  }
  return true;
}

TEST(SafetyLayerLink, RunsAtTheEdgeAndSeesWhatAnOnboardControllerSees) {
  const int k = 2;  // 200 ms at dt = 0.1 s
  const core::Model model = core::testing::EditedModel([](core::ScenarioConfig* c) {
    c->link.latency_ms = 200.0;
    c->num_nces = 12;  // crowded, so that constraints are built often
    c->nce_speed = 0.3;
  });
  SafetyConfig config;
  config.problem.braking_decel = 0.5;
  config.ipopt.time_budget_ms = 1e4;
  SafetyLayer onboard_inner(std::make_unique<planners::PotentialController>(), config);
  SafetyLayer edge_inner(std::make_unique<planners::PotentialController>(
                             planners::PotentialConfig{}, core::Placement::kEdge),
                         config);
  EXPECT_EQ(onboard_inner.placement(), core::Placement::kEdge);
  EXPECT_EQ(edge_inner.placement(), core::Placement::kEdge);

  planners::PotentialController potential;
  core::Rng rng(17);
  int compared = 0, with_constraints = 0, delayed_differs = 0;
  for (std::int64_t episode = 0; episode < 4; ++episode) {
    core::EpisodeState s;
    core::ResetEpisode(model, 4, episode, &s);
    std::vector<core::EpisodeState> history;
    std::vector<Vec3> actions(s.uavs.size());
    core::StepResult result;
    while (!s.done && s.t < 150) {
      history.push_back(s);
      const core::EpisodeState& old = history[std::max(0, s.t - k)];
      for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) {
        if (!s.uavs[i].active()) continue;
        const Vec3 nominal(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
        ProblemOptions options = config.problem;
        options.sensing_range = onboard_inner.LayerSensingRange(model);
        options.onboard_view = true;
        ProjectionProblem seen, want, fresh;
        const NominalCheck a = BuildProblem(model, s, i, nominal, options, &seen);
        options.onboard_view = false;
        const NominalCheck b = BuildProblem(model, Composite(old, s, i), i, nominal, options, &want);
        BuildProblem(model, s, i, nominal, options, &fresh);
        ASSERT_EQ(a.safe, b.safe);
        ASSERT_EQ(a.provably_infeasible, b.provably_infeasible);
        ASSERT_TRUE(SameProblem(seen, want)) << "episode " << episode << " t " << s.t << " uav " << i;
        // The layer's own projection: the delayed world around an onboard controller, the
        // current one around an edge controller.
        ASSERT_EQ(onboard_inner.Project(model, s, i, nominal).action,
                  onboard_inner.Project(model, Composite(old, s, i), i, nominal).action);
        ASSERT_EQ(edge_inner.Project(model, s, i, nominal).action,
                  edge_inner.Project(model, Composite(s, s, i), i, nominal).action);
        ASSERT_TRUE(ActionIsSafe(model, s, i, nominal, options.sensing_range, true) ==
                    ActionIsSafe(model, Composite(old, s, i), i, nominal, options.sensing_range));
        ++compared;
        with_constraints += !seen.constraints.empty();
        delayed_differs += !SameProblem(seen, fresh);
      }
      potential.Act(model, s, nullptr, &actions);
      core::Step(model, actions, &s, &result);
    }
  }
  EXPECT_GT(compared, 500);
  EXPECT_GT(with_constraints, 20);
  EXPECT_GT(delayed_differs, 20);  // the delayed view is not the current one
}

}  // namespace
}  // namespace vp::safety
