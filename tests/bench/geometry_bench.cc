// Cost per query of the geometry kernel's backends: the closed form (hot path and full result),
// the whole vertiport structure, FCL single queries and the FCL broadphase scene, and the CGAL
// exact reference. Inputs are precomputed random configurations cycled through, so neither
// the branch predictor nor the cache sees one constant point. Run from the repository root
// (data/vertiport.yaml).

#include "base/rng.h"
#include "geometry/closed_form.h"
#include "geometry/exact_reference.h"
#include "geometry/fcl_backend.h"
#include "geometry/vertiport_structure.h"

#include <benchmark/benchmark.h>

#include <vector>

namespace vp::geometry {
namespace {

constexpr std::size_t kInputs = 4096;  // a power of two: the index wraps with a mask

struct Config {
  Sphere sphere;
  Cylinder cylinder;
};

/// Random spheres around random oblique cylinders: outside, touching, overlapping, inside.
const std::vector<Config>& Configs() {
  static const std::vector<Config> configs = [] {
    core::Rng rng(42);
    std::vector<Config> out(kInputs);
    for (Config& c : out) {
      for (int k = 0; k < 3; ++k) c.cylinder.center[k] = rng.Uniform(-2, 2);
      for (int k = 0; k < 3; ++k) c.cylinder.axis[k] = rng.Normal();
      c.cylinder.axis.normalize();
      c.cylinder.radius = rng.Uniform(0.05, 0.5);
      c.cylinder.length = rng.Uniform(0.1, 2.0);
      const double extent = c.cylinder.half_length() + c.cylinder.radius + 0.5;
      for (int k = 0; k < 3; ++k) {
        c.sphere.center[k] = c.cylinder.center[k] + rng.Uniform(-extent, extent);
      }
      c.sphere.radius = rng.Uniform(0.05, 0.3);
    }
    return out;
  }();
  return configs;
}

/// Random UAV positions in the airspace near the structure (x, y in [-1.5, 1.5], z in [0, 2.5]).
const std::vector<Vec3>& AirspacePoints() {
  static const std::vector<Vec3> points = [] {
    core::Rng rng(43);
    std::vector<Vec3> out(kInputs);
    for (Vec3& p : out) {
      p.x() = rng.Uniform(-1.5, 1.5);
      p.y() = rng.Uniform(-1.5, 1.5);
      p.z() = rng.Uniform(0.0, 2.5);
    }
    return out;
  }();
  return points;
}

const VertiportStructure& Structure() {
  static const VertiportStructure structure = VertiportStructure::Load("data/vertiport.yaml");
  return structure;
}

void BM_ClosedFormPointCylinderSignedDistance(benchmark::State& state) {
  const std::vector<Config>& in = Configs();
  std::size_t i = 0;
  for (auto _ : state) {
    const Config& c = in[i++ & (kInputs - 1)];
    benchmark::DoNotOptimize(PointCylinderSignedDistance(c.sphere.center, c.cylinder));
  }
}
BENCHMARK(BM_ClosedFormPointCylinderSignedDistance);

void BM_ClosedFormSphereCylinderWithNearestPoints(benchmark::State& state) {
  const std::vector<Config>& in = Configs();
  std::size_t i = 0;
  for (auto _ : state) {
    const Config& c = in[i++ & (kInputs - 1)];
    DistanceResult r = SphereCylinderDistance(c.sphere, c.cylinder);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_ClosedFormSphereCylinderWithNearestPoints);

void BM_StructurePointDistance(benchmark::State& state) {
  const VertiportStructure& vp = Structure();
  const std::vector<Vec3>& in = AirspacePoints();
  std::size_t i = 0;
  for (auto _ : state) {
    StructureDistance d = vp.PointDistance(in[i++ & (kInputs - 1)]);
    benchmark::DoNotOptimize(d);
  }
}
BENCHMARK(BM_StructurePointDistance);

void BM_StructureUavSphereDistance(benchmark::State& state) {
  const VertiportStructure& vp = Structure();
  const std::vector<Vec3>& in = AirspacePoints();
  std::size_t i = 0;
  for (auto _ : state) {
    DistanceResult r = vp.SphereDistance({in[i++ & (kInputs - 1)], 0.1});
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_StructureUavSphereDistance);

void BM_FclSphereCylinder(benchmark::State& state) {
  const std::vector<Config>& in = Configs();
  const DistanceRequest request{state.range(0) != 0};
  std::size_t i = 0;
  for (auto _ : state) {
    const Config& c = in[i++ & (kInputs - 1)];
    FclDistanceResult r = FclSphereCylinderDistance(c.sphere, c.cylinder, request);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_FclSphereCylinder)->ArgName("nearest_points")->Arg(0)->Arg(1);

void BM_FclSceneSphereToStructure(benchmark::State& state) {
  const std::vector<Vec3>& in = AirspacePoints();
  FclScene scene(Structure(), {0.1});
  std::size_t i = 0;
  for (auto _ : state) {
    scene.SetSpherePosition(0, in[i++ & (kInputs - 1)]);
    scene.Update();
    FclDistanceResult r = scene.SphereToStructure(0, {false});
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_FclSceneSphereToStructure);

/// One simulator step's worth of contact search: 6 UAVs and 4 NCEs moved, then all pairs
/// within the collision margin (0.1 m).
void BM_FclSceneContactsWithin(benchmark::State& state) {
  const std::vector<Vec3>& in = AirspacePoints();
  const std::vector<double> radii = {0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.25, 0.25, 0.25, 0.25};
  FclScene scene(Structure(), radii);
  std::size_t i = 0;
  for (auto _ : state) {
    for (int s = 0; s < scene.num_spheres(); ++s) {
      scene.SetSpherePosition(s, in[i++ & (kInputs - 1)]);
    }
    scene.Update();
    std::vector<FclScene::Contact> contacts = scene.ContactsWithin(0.1);
    benchmark::DoNotOptimize(contacts.data());
  }
}
BENCHMARK(BM_FclSceneContactsWithin);

void BM_CgalExactPointCylinder(benchmark::State& state) {
  const std::vector<Config>& in = Configs();
  std::size_t i = 0;
  for (auto _ : state) {
    const Config& c = in[i++ & (kInputs - 1)];
    ExactPointCylinder e =
        ExactPointCylinderDistance(c.sphere.center, c.cylinder, c.sphere.radius, 0.1);
    benchmark::DoNotOptimize(e);
  }
}
BENCHMARK(BM_CgalExactPointCylinder);

}  // namespace
}  // namespace vp::geometry

BENCHMARK_MAIN();
