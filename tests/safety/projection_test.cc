// The projection model: exact derivatives against finite differences, the certified analytic
// optimum against Ipopt, and the re-check against the simulator.

#include "safety/ipopt_projection.h"
#include "safety/projection.h"

#include "base/rng.h"
#include "core/simulator.h"
#include "geometry/closed_form.h"
#include "tests/core/test_world.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>

namespace vp::safety {
namespace {

using core::Vec3;

Vec3 RandomUnit(core::Rng* rng) {
  for (;;) {
    const Vec3 v(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1));
    if (v.norm() > 0.1 && v.norm() <= 1.0) return v.normalized();
  }
}

Vec3 RandomInBall(core::Rng* rng, double radius) {
  for (;;) {
    const Vec3 v(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(-1, 1));
    if (v.norm() <= 1.0) return radius * v;
  }
}

geometry::Cylinder RandomCylinder(core::Rng* rng) {
  geometry::Cylinder c;
  c.center = Vec3(rng->Uniform(-1, 1), rng->Uniform(-1, 1), rng->Uniform(0, 2));
  c.axis = RandomUnit(rng);
  c.radius = rng->Uniform(0.05, 0.5);
  c.length = rng->Uniform(0.1, 2.0);
  return c;
}

// A point near the cylinder in a chosen region: 0 side, 1 cap, 2 rim, 3 inside.
Vec3 PointNear(const geometry::Cylinder& c, int region, core::Rng* rng) {
  const Vec3 e = geometry::AnyPerpendicular(c.axis);
  const Vec3 f = c.axis.cross(e);
  const double angle = rng->Uniform(0, 2 * M_PI);
  const Vec3 radial = std::cos(angle) * e + std::sin(angle) * f;
  const double h = c.half_length();
  const double side = rng->Uniform() < 0.5 ? -1.0 : 1.0;
  double axial = 0, rho = 0;
  switch (region) {
    case 0: axial = rng->Uniform(-0.9, 0.9) * h; rho = c.radius + rng->Uniform(0.02, 0.5); break;
    case 1: axial = side * (h + rng->Uniform(0.02, 0.5)); rho = rng->Uniform(0.05, 0.95) * c.radius; break;
    case 2: axial = side * (h + rng->Uniform(0.02, 0.5)); rho = c.radius + rng->Uniform(0.02, 0.5); break;
    default: axial = rng->Uniform(-0.9, 0.9) * h; rho = rng->Uniform(0.1, 0.9) * c.radius; break;
  }
  return c.center + axial * c.axis + rho * radial;
}

TEST(CylinderDistanceDerivatives, MatchKernelAndFiniteDifferences) {
  core::Rng rng(11);
  const double eps = 1e-6;
  for (int trial = 0; trial < 400; ++trial) {
    const geometry::Cylinder c = RandomCylinder(&rng);
    const int region = trial % 4;
    const Vec3 y = PointNear(c, region, &rng);
    const geometry::DistanceDerivatives d = geometry::CylinderDistanceDerivatives(y, c);
    EXPECT_EQ(d.distance, geometry::PointCylinderSignedDistance(y, c));
    for (int i = 0; i < 3; ++i) {
      const Vec3 dy = eps * Vec3::Unit(i);
      const geometry::DistanceDerivatives lo = geometry::CylinderDistanceDerivatives(y - dy, c);
      const geometry::DistanceDerivatives hi = geometry::CylinderDistanceDerivatives(y + dy, c);
      EXPECT_NEAR(d.gradient[i], (hi.distance - lo.distance) / (2 * eps), 1e-6)
          << "region " << region << " component " << i;
      const Vec3 column = (hi.gradient - lo.gradient) / (2 * eps);
      for (int j = 0; j < 3; ++j) {
        EXPECT_NEAR(d.hessian(j, i), column[j], 1e-4 * (1.0 + std::abs(column[j])))
            << "region " << region << " entry " << j << "," << i;
      }
    }
    EXPECT_NEAR(d.gradient.norm(), 1.0, 1e-12);
  }
}

// A problem with every constraint kind around UAV 0 of a quiet paper state.
ProjectionProblem MixedProblem(core::Rng* rng, double braking) {
  ProjectionProblem p;
  p.p = Vec3(0.5, 0.2, 1.0);
  p.v = RandomInBall(rng, 0.9);
  p.dt = 0.1;
  p.a_limit = 1.0;
  p.v_limit = 1.0;
  p.braking_decel = braking;
  p.nominal = RandomInBall(rng, 1.2);
  const Vec3 y0 = p.NextPosition(Vec3::Zero());
  for (int k = 0; k < 3; ++k) {
    CollisionConstraint c;
    c.entity = core::CollisionKind::kUav;
    c.center = y0 + RandomUnit(rng) * rng->Uniform(0.35, 0.8);
    c.velocity = RandomInBall(rng, 0.5);
    c.threshold = 0.3;
    c.normal = (y0 - c.center).normalized();
    c.scale = 0.005 + rng->Uniform(0.0, 0.1);
    c.curvature_bound = 0.1;
    p.constraints.push_back(c);
  }
  return p;
}

TEST(EvaluateConstraint, DerivativesMatchFiniteDifferences) {
  core::Rng rng(5);
  static const geometry::Shape cylinder = geometry::Shape::Of({Vec3(0.5, 0.2, 0.3), Vec3::UnitZ(), 0.2, 0.2});
  const double eps = 1e-6;
  for (int trial = 0; trial < 200; ++trial) {
    ProjectionProblem p = MixedProblem(&rng, trial % 2 ? 0.5 : 0.0);
    CollisionConstraint c;
    c.entity = core::CollisionKind::kStructure;
    c.shape = &cylinder;
    c.threshold = 0.2;
    c.normal = Vec3::UnitZ();
    c.scale = 0.01;
    p.constraints.push_back(c);
    const Vec3 a = RandomInBall(&rng, 1.0);
    for (int row = 0; row < p.num_constraints(); ++row) {
      const ConstraintValue g = EvaluateConstraint(p, row, a, true);
      for (int i = 0; i < 3; ++i) {
        const Vec3 da = eps * Vec3::Unit(i);
        const ConstraintValue lo = EvaluateConstraint(p, row, a - da, true);
        const ConstraintValue hi = EvaluateConstraint(p, row, a + da, true);
        const double fd = (hi.value - lo.value) / (2 * eps);
        EXPECT_NEAR(g.gradient[i], fd, 1e-5 * (1.0 + std::abs(fd))) << "row " << row;
        const Vec3 column = (hi.gradient - lo.gradient) / (2 * eps);
        for (int j = 0; j < 3; ++j) {
          EXPECT_NEAR(g.hessian(j, i), column[j], 1e-4 * (1.0 + std::abs(column[j])))
              << "row " << row << " entry " << j << "," << i;
        }
      }
    }
  }
}

// Against Ipopt from several starts: a certified point is never worse than Ipopt's and is
// feasible; on problems it does certify, Ipopt does not find anything better.
TEST(CertifiedProjection, IsNeverWorseThanIpopt) {
  core::Rng rng(3);
  int certified = 0, compared = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const ProjectionProblem p = MixedProblem(&rng, trial % 3 ? 0.5 : 0.0);
    Vec3 start = p.nominal, a;
    if (!CertifiedProjection(p, 2, &a, &start)) continue;
    ++certified;
    EXPECT_GE(MinConstraint(p, a), -kFeasibilityTolerance);
    const double objective = (a - p.nominal).squaredNorm();
    IpoptOptions options;
    options.time_budget_ms = 1e4;  // no wall-clock stop on a loaded machine
    for (const Vec3& s : {Vec3::Zero().eval(), p.nominal, RandomInBall(&rng, 1.0)}) {
      const SolverResult r = SolveWithIpopt(p, s, options);
      if (r.outcome != SolverOutcome::kSolved) continue;
      ++compared;
      EXPECT_LE(objective, (r.action - p.nominal).squaredNorm() + 1e-6) << "trial " << trial;
    }
  }
  EXPECT_GT(certified, 100);
  EXPECT_GT(compared, 200);
}

TEST(ActionIsSafe, UsesTheSimulatorsStepAndPlainThresholds) {
  const core::Model model = core::testing::PaperModel();
  core::EpisodeState s = core::testing::QuietState(model);
  // UAV 1 parked just beyond the collision threshold from where UAV 0 will be.
  s.uavs[1].p = s.uavs[0].p + Vec3(model.uav_uav_threshold() + 1e-4, 0, 0);
  EXPECT_TRUE(ActionIsSafe(model, s, 0, Vec3::Zero()));
  // Towards it: the next position crosses the threshold.
  s.uavs[0].v = Vec3(0.01, 0, 0);
  EXPECT_FALSE(ActionIsSafe(model, s, 0, Vec3::Zero()));
  EXPECT_FALSE(ActionIsSafe(model, s, 0, Vec3(1.1, 0, 0)));  // over a_max
  EXPECT_FALSE(ActionIsSafe(model, s, 0, Vec3(NAN, 0, 0)));
}

}  // namespace
}  // namespace vp::safety
