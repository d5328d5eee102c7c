// StructureOccupancy: the planners' pre-check lookup and the cost of building the tree.
// Run from the repository root (data/vertiport.yaml).

#include "base/rng.h"
#include "geometry/occupancy.h"
#include "geometry/vertiport_structure.h"

#include <benchmark/benchmark.h>

#include <cstdint>
#include <vector>

namespace {

using vp::geometry::OccupancyOptions;
using vp::geometry::StructureOccupancy;
using vp::geometry::Vec3;
using vp::geometry::VertiportStructure;

const VertiportStructure& Vertiport() {
  static const VertiportStructure structure = VertiportStructure::Load("data/vertiport.yaml");
  return structure;
}

/// Random points in a box; a power-of-two count so the loop can wrap with a mask. Many more
/// than fit in a branch predictor's history, so the lookups are not trained on the pattern.
std::vector<Vec3> RandomPoints(const Vec3& lo, const Vec3& hi, std::uint64_t seed) {
  vp::core::Rng rng(seed);
  std::vector<Vec3> points(1 << 16);
  for (Vec3& p : points) {
    p = {rng.Uniform(lo.x(), hi.x()), rng.Uniform(lo.y(), hi.y()), rng.Uniform(lo.z(), hi.z())};
  }
  return points;
}

/// Built once: the benchmark library calls each benchmark function several times.
const StructureOccupancy& DefaultOccupancy() {
  static const StructureOccupancy occupancy(Vertiport(), OccupancyOptions{});
  return occupancy;
}

void RunLookups(benchmark::State& state, const std::vector<Vec3>& points) {
  const StructureOccupancy& occupancy = DefaultOccupancy();
  const std::size_t mask = points.size() - 1;
  std::size_t i = 0, hits = 0;
  for (auto _ : state) {
    const bool occupied = occupancy.IsOccupied(points[i++ & mask]);
    hits += occupied;
    benchmark::DoNotOptimize(occupied);
  }
  state.counters["occupied_fraction"] = double(hits) / double(state.iterations());
}

/// The airspace of SPEC section 2: most points are far from the structure.
void BM_IsOccupied_Airspace(benchmark::State& state) {
  RunLookups(state, RandomPoints({-5, -5, 0}, {5, 5, 5}, 1));
}
BENCHMARK(BM_IsOccupied_Airspace);

/// Points around the structure only: every lookup reads the bitmap.
void BM_IsOccupied_NearStructure(benchmark::State& state) {
  Vec3 lo, hi;
  Vertiport().Bounds(&lo, &hi);
  RunLookups(state, RandomPoints(lo - Vec3::Constant(0.3), hi + Vec3::Constant(0.3), 2));
}
BENCHMARK(BM_IsOccupied_NearStructure);

/// For scale: the exact closed-form verdict the pre-check saves, over all components.
void BM_ExactPointDistance_Airspace(benchmark::State& state) {
  const std::vector<Vec3> points = RandomPoints({-5, -5, 0}, {5, 5, 5}, 1);
  const std::size_t mask = points.size() - 1;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(Vertiport().PointDistance(points[i++ & mask]));
  }
}
BENCHMARK(BM_ExactPointDistance_Airspace);

/// Building (voxel tests, insertion, pruning, bitmap) at the default 0.05 m / 0.2 m.
void BM_BuildTree(benchmark::State& state) {
  const OccupancyOptions options{0.05, 0.2};
  for (auto _ : state) {
    const StructureOccupancy occupancy(Vertiport(), options);
    benchmark::DoNotOptimize(occupancy.NumOccupiedVoxels());
  }
}
BENCHMARK(BM_BuildTree)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
