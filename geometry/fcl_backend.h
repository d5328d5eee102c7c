#pragma once
/// FCL 0.7 (with libccd) as an independent second backend behind the same request/result
/// interface as the closed form, used to validate it (validate-geometry, tests, benchmarks):
/// it lives in vp::geometry_exact beside the CGAL reference, and nothing in the simulation loop
/// links it. FCL headers stay inside fcl_backend.cc.
///
/// Traps handled inside: FCL 0.7.0 returns -1 for penetrating pairs unless signed distance is
/// requested, and its libccd paths can throw std::logic_error at degenerate configurations;
/// those are caught and reported as `ok = false`, never propagated.

#include "geometry/closed_form.h"
#include "geometry/vertiport_structure.h"

#include <memory>
#include <vector>

namespace vp::geometry {

/// Outcome of one FCL query; `ok == false` means FCL failed (exception or non-finite output).
struct FclDistanceResult {
  bool ok = true;
  DistanceResult result;
};

/// One sphere-cylinder query through fcl::distance with signed distance enabled.
FclDistanceResult FclSphereCylinderDistance(const Sphere& sphere, const Cylinder& cylinder,
                                            const DistanceRequest& request = {});

/// Broad-phase scene: the static structure plus moving spheres (UAVs, NCEs), kept in FCL's
/// dynamic AABB tree managers. Positions are updated in place; queries return the nearest
/// structure component per sphere and colliding pairs within a margin.
class FclScene {
 public:
  /// `sphere_radii`: one entry per moving sphere (their ids are the indices).
  FclScene(const VertiportStructure& structure, const std::vector<double>& sphere_radii);
  ~FclScene();
  FclScene(FclScene&&) noexcept;
  FclScene& operator=(FclScene&&) noexcept;

  int num_spheres() const;
  void SetSpherePosition(int id, const Vec3& center);
  /// Call after a batch of SetSpherePosition and before queries.
  void Update();

  /// Nearest structure component to sphere `id` (result.component), signed.
  FclDistanceResult SphereToStructure(int id, const DistanceRequest& request = {}) const;

  /// Pairs (i < j) of moving spheres whose surfaces are within `margin` m, and pairs
  /// (sphere, component) within `margin` m of the structure.
  struct Contact {
    int sphere = -1;
    int other = -1;        ///< other sphere id, or -1 for the structure
    int component = -1;    ///< structure component, or -1 for a sphere pair
    double distance = 0.0; ///< signed surface distance, m
  };
  std::vector<Contact> ContactsWithin(double margin) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vp::geometry
