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
  c->distance = distance;
  auto& f = c->f;
  f.fill(0.0f);
  f[static_cast<int>(type)] = 1.0f;
  for (int i = 0; i < 3; ++i) {
    f[3 + i] = static_cast<float>(rel_p[i]);
    f[6 + i] = static_cast<float>(rel_v[i]);
    f[10 + i] = static_cast<float>(axis[i]);
  }
  f[9] = static_cast<float>(radius);
  f[13] = static_cast<float>(half_length);
  f[14] = static_cast<float>(distance);
}

}  // namespace

void AppendAgentObservation(const Model& model, const EpisodeState& state, int uav,
                            Observation* out, const ObservationOptions& options) {
  const ScenarioConfig& c = model.config();
  const double range = options.sensing_range > 0.0 ? options.sensing_range : c.sensing_range;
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
  for (int j = 0; j < static_cast<int>(state.uavs.size()); ++j) {
    const UavState& o = state.uavs[j];
    if (j == uav || !o.active()) continue;
    const double d = (o.p - me.p).norm() - 2.0 * c.uav_radius;
    if (d > range) continue;
    Fill(&cand, EntityType::kUav, o.p - me.p, o.v - me.v, c.uav_radius, Vec3::Zero(), 0.0, d);
    candidates.push_back(cand);
  }
  for (const NceState& o : state.nces) {
    const double d = (o.p - me.p).norm() - c.uav_radius - c.nce_radius;
    if (d > range) continue;
    Fill(&cand, EntityType::kNce, o.p - me.p, o.v - me.v, c.nce_radius, Vec3::Zero(), 0.0, d);
    candidates.push_back(cand);
  }
  for (const geometry::Component& comp : model.structure().components()) {
    const double d = geometry::SignedDistance(me.p, comp.shape) - c.uav_radius;
    if (d > range) continue;
    const geometry::ShapeFeatures s = geometry::FeaturesOf(comp.shape);
    Fill(&cand, EntityType::kStructure, s.center - me.p, -me.v, s.radius, s.axis, s.half_length, d);
    candidates.push_back(cand);
  }
  // Nearest first (ties by insertion order) so fixed-size encoders (NNO) take a prefix.
  std::stable_sort(candidates.begin(), candidates.end(),
                   [](const Candidate& a, const Candidate& b) { return a.distance < b.distance; });
  for (const Candidate& k : candidates) out->entities.insert(out->entities.end(), k.f.begin(), k.f.end());
  out->entity_offset.push_back(out->entity_offset.back() + static_cast<int>(candidates.size()));
  ++out->num_agents;
}

void BuildObservation(const Model& model, const EpisodeState& state, Observation* out,
                      const ObservationOptions& options) {
  out->Clear();
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    if (state.uavs[i].active()) AppendAgentObservation(model, state, i, out, options);
  }
}

}  // namespace vp::core
