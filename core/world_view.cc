#include "core/world_view.h"

#include <limits>

namespace vp::core {

void WorldView::Reset(const Model& model) {
  model_ = &model;
  const ScenarioConfig& c = model.config();
  const auto& components = model.structure().components();
  structure_.clear();
  for (int k = 0; k < static_cast<int>(components.size()); ++k) {
    const geometry::ShapeFeatures f = geometry::FeaturesOf(components[k].shape);
    Entity e;
    e.type = EntityType::kStructure;
    e.index = k;
    e.shape = &components[k].shape;
    e.p = f.center;
    e.radius = f.radius;
    e.threshold = model.structure_threshold();
    e.contact[0] = c.uav_radius;
    structure_.push_back(e);
  }
}

Entity WorldView::MakeUav(int index, const Vec3& p, const Vec3& v) const {
  const ScenarioConfig& c = model_->config();
  Entity e;
  e.type = EntityType::kUav;
  e.index = index;
  e.p = p;
  e.v = v;
  e.radius = c.uav_radius;
  e.threshold = model_->uav_uav_threshold();
  e.contact[0] = 2.0 * c.uav_radius;
  return e;
}

Entity WorldView::MakeNce(int index, const Vec3& p, const Vec3& v) const {
  const ScenarioConfig& c = model_->config();
  Entity e;
  e.type = EntityType::kNce;
  e.index = index;
  e.p = p;
  e.v = v;
  e.radius = c.nce_radius;
  e.threshold = model_->uav_nce_threshold();
  e.contact[0] = c.uav_radius;
  e.contact[1] = c.nce_radius;
  return e;
}

void WorldView::Update(const EpisodeState& state, const std::vector<std::uint8_t>* uav_mask) {
  uavs_.clear();
  nces_.clear();
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    const UavState& u = state.uavs[i];
    if (uav_mask ? !(*uav_mask)[i] : !u.active()) continue;
    uavs_.push_back(MakeUav(i, u.p, u.v));
  }
  for (int k = 0; k < static_cast<int>(state.nces.size()); ++k) {
    nces_.push_back(MakeNce(k, state.nces[k].p, state.nces[k].v));
  }
}

void WorldView::UpdateAsSeenBy(const EpisodeState& state, int uav) {
  const EdgeLink& link = state.link;
  if (!link.enabled()) {
    Update(state);
    return;
  }
  uavs_.clear();
  nces_.clear();
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    if (i == uav) {
      const UavState& u = state.uavs[i];
      if (u.active()) uavs_.push_back(MakeUav(i, u.p, u.v));
      continue;
    }
    const HeardEntity& h = link.heard_uav(uav, i);
    if (h.present) uavs_.push_back(MakeUav(i, h.p, h.v));
  }
  for (int k = 0; k < static_cast<int>(state.nces.size()); ++k) {
    const HeardEntity& h = link.heard_nce(uav, k);
    nces_.push_back(MakeNce(k, h.p, h.v));
  }
}

const Entity* WorldView::NearestStructure(const Vec3& p, double* distance) const {
  const Entity* best = nullptr;
  *distance = std::numeric_limits<double>::infinity();
  for (const Entity& e : structure_) {
    const double d = CentreDistance(e, p);
    if (d < *distance) {
      *distance = d;
      best = &e;
    }
  }
  return best;
}

}  // namespace vp::core
