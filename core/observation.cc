#include "core/observation.h"

#include <algorithm>
#include <array>

namespace vp::core {
namespace {

struct Candidate {
  double distance;
  std::array<float, kEntityFeatures> f;
};

void Fill(Candidate* c, EntityType type, const Vec3& rel_p, const Vec3& rel_v, double radius,
          const Vec3& axis, double half_length, double distance) {
  namespace ef = entity_feature;
  c->distance = distance;
  auto& f = c->f;
  f.fill(0.0f);
  f[ef::kTypeOneHot + static_cast<int>(type)] = 1.0f;
  for (int i = 0; i < 3; ++i) {
    f[ef::kRelativePosition + i] = static_cast<float>(rel_p[i]);
    f[ef::kRelativeVelocity + i] = static_cast<float>(rel_v[i]);
    f[ef::kAxis + i] = static_cast<float>(axis[i]);
  }
  f[ef::kRadius] = static_cast<float>(radius);
  f[ef::kHalfLength] = static_cast<float>(half_length);
  f[ef::kSurfaceDistance] = static_cast<float>(distance);
}

}  // namespace

void AppendAgentObservation(const WorldView& world, const EpisodeState& state, int uav,
                            Observation* out, const ObservationOptions& options) {
  const double range = options.RangeFor(world.model().config());
  const UavState& me = state.uavs[uav];
  if (out->entity_offset.empty()) out->entity_offset.push_back(0);

  out->agent_uav.push_back(uav);
  const Vec3 rel_dest = me.mission.destination - me.p;
  for (int i = 0; i < 3; ++i) out->ego.push_back(static_cast<float>(rel_dest[i]));
  for (int i = 0; i < 3; ++i) out->ego.push_back(static_cast<float>(me.p[i]));
  for (int i = 0; i < 3; ++i) out->ego.push_back(static_cast<float>(me.v[i]));

  // At most (UAVs - 1) + NCEs + components candidates; a small fixed buffer per call.
  thread_local std::vector<Candidate> candidates;
  candidates.clear();
  Candidate cand;
  auto consider = [&](const Entity& e) {
    const double d = WorldView::SurfaceGap(e, WorldView::CentreDistance(e, me.p));
    if (!InSensingRange(d, range)) return;
    if (e.is_sphere()) {
      Fill(&cand, e.type, e.p - me.p, e.v - me.v, e.radius, Vec3::Zero(), 0.0, d);
    } else {
      const geometry::ShapeFeatures s = geometry::FeaturesOf(*e.shape);
      Fill(&cand, e.type, s.center - me.p, -me.v, s.radius, s.axis, s.half_length, d);
    }
    candidates.push_back(cand);
  };
  for (const Entity& e : world.uavs()) {
    if (e.index != uav) consider(e);
  }
  for (const Entity& e : world.nces()) consider(e);
  for (const Entity& e : world.structure()) consider(e);
  // Nearest first (ties by insertion order) so fixed-size encoders (NNO) take a prefix.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
  for (const Candidate& k : candidates) out->entities.insert(out->entities.end(), k.f.begin(), k.f.end());
  out->entity_offset.push_back(out->entity_offset.back() + static_cast<int>(candidates.size()));
  ++out->num_agents;
}

void AppendAgentObservation(const Model& model, const EpisodeState& state, int uav,
                            Observation* out, const ObservationOptions& options) {
  thread_local WorldView world;
  world.Reset(model);
  world.UpdateAsSeenBy(state, uav);
  AppendAgentObservation(world, state, uav, out, options);
}

void BuildObservation(const Model& model, const EpisodeState& state, Observation* out,
                      const ObservationOptions& options) {
  out->Clear();
  thread_local WorldView world;
  world.Reset(model);
  // One view for all with an ideal link; otherwise each UAV's own (core/link.h).
  const bool per_uav = state.link.enabled();
  if (!per_uav) world.Update(state);
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    if (!state.uavs[i].active()) continue;
    if (per_uav) world.UpdateAsSeenBy(state, i);
    AppendAgentObservation(world, state, i, out, options);
  }
}

}  // namespace vp::core
