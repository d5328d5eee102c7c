#pragma once
/// The world as every consumer sees it at one step: one list of entities {type, index, shape,
/// position, velocity, collision threshold against a UAV}, built from the immutable model (the
/// structure, once) and the episode state (UAVs and NCEs, per step). The simulator's collision
/// check, the observation, the reactive planners, the OMPL planners' obstacle predictions and
/// the safety layer all read it, so an entity kind, a shape or a threshold is defined here once.
///
/// Distances follow one convention: CentreDistance(e, p) is measured from a UAV centre p to the
/// entity's core, the centre for spheres (UAVs, NCEs) and the solid's surface (signed) for
/// structure components; a collision is CentreDistance <= threshold.

#include "core/scenario.h"
#include "core/state.h"
#include "geometry/shape.h"

#include <cstdint>
#include <vector>

namespace vp::core {

/// Entity types, in the order of the observation's one-hot (SPEC section 4).
enum class EntityType : std::uint8_t { kUav = 0, kNce = 1, kStructure = 2 };

/// One UAV, NCE or structure component.
struct Entity {
  EntityType type = EntityType::kUav;
  int index = -1;                          ///< UAV, NCE or component index
  const geometry::Shape* shape = nullptr;  ///< components: the solid (owned by the model); spheres: null
  Vec3 p = Vec3::Zero();                   ///< centre, m (components: the shape's centre)
  Vec3 v = Vec3::Zero();                   ///< velocity, m/s (components: zero)
  double radius = 0.0;                     ///< sphere radius, m (components: the shape's radius)
  /// Collision threshold against a UAV on CentreDistance, m: r_uav + r + delta (spheres),
  /// r_uav + delta (components). The model's thresholds, not recomputed.
  double threshold = 0.0;
  /// r_uav + r (spheres) or r_uav (components) as two terms subtracted in turn by SurfaceGap,
  /// m: (2 r_uav, 0) for UAVs, (r_uav, r_nce) for NCEs, (r_uav, 0) for components. The split
  /// keeps the floating-point rounding of the results recorded before the world view existed.
  double contact[2] = {0.0, 0.0};

  bool is_sphere() const { return shape == nullptr; }
};

class WorldView {
 public:
  WorldView() = default;
  /// The structure entities (fixed for the model's lifetime); no moving entities yet.
  explicit WorldView(const Model& model) { Reset(model); }
  /// Rebinds to `model`: rebuilds the structure entities, reusing the buffers.
  void Reset(const Model& model);

  /// Rebuilds the moving entities from `state`: every UAV with mask[i] != 0 (default: the
  /// active ones) and every NCE.
  void Update(const EpisodeState& state, const std::vector<std::uint8_t>* uav_mask = nullptr);
  /// Rebuilds the moving entities as UAV `uav` knows them (an onboard controller's view, see
  /// core/link.h): itself fresh from `state` (if active), the other UAVs that were flying and
  /// every NCE as of the newest update it received over the edge link. With an ideal link
  /// exactly Update(state).
  void UpdateAsSeenBy(const EpisodeState& state, int uav);

  const Model& model() const { return *model_; }
  const std::vector<Entity>& uavs() const { return uavs_; }  ///< ascending UAV index
  const std::vector<Entity>& nces() const { return nces_; }
  const std::vector<Entity>& structure() const { return structure_; }  ///< component order

  /// From a UAV centre at `p` to the entity's core (see the file comment), m.
  static double CentreDistance(const Entity& e, const Vec3& p) {
    return e.is_sphere() ? (e.p - p).norm() : geometry::SignedDistance(p, *e.shape);
  }
  /// Surface-to-surface gap between a UAV sphere and the entity at centre distance d, m.
  static double SurfaceGap(const Entity& e, double d) { return (d - e.contact[0]) - e.contact[1]; }

  /// The structure entity nearest to a UAV centre at `p` (the first on ties; null without a
  /// structure) and its centre distance in `*distance` (+inf without one; NaN p gives none).
  const Entity* NearestStructure(const Vec3& p, double* distance) const;

 private:
  Entity MakeUav(int index, const Vec3& p, const Vec3& v) const;
  Entity MakeNce(int index, const Vec3& p, const Vec3& v) const;

  const Model* model_ = nullptr;
  std::vector<Entity> uavs_, nces_, structure_;
};

}  // namespace vp::core
