#pragma once
/// The portable vertiport as data: its capped-cylinder components, the pads' landing points and
/// the entry/exit region A. Loaded from data/vertiport.yaml; nothing about it is hard-coded.

#include "geometry/closed_form.h"
#include "geometry/shape.h"

#include <cstdint>

#include <string>
#include <vector>

namespace vp::geometry {

/// What a component is for (YAML `kind:`); only pads carry landing points.
enum class ComponentKind : std::uint8_t { kPad, kFrame, kSpine, kBase };

/// "pad", "frame", "spine", "base".
const char* ToString(ComponentKind kind);

struct Component {
  std::string name;   ///< unique, e.g. "pad_lower_px"
  ComponentKind kind = ComponentKind::kFrame;
  Shape shape;        ///< the solid (YAML `shape:`, default cylinder)
};

/// A pad that UAVs land on and take off from.
struct LandingPad {
  int component = -1;                ///< index of the pad's cylinder
  Vec3 landing_point = Vec3::Zero();  ///< mission end/start point above the pad, m
};

/// Entry/exit region A: a horizontal grid of mission start/end points.
struct EntryRegion {
  Vec3 center = Vec3::Zero();  ///< m
  double size_x = 0.0;         ///< extent of the grid along x, m (outermost points at ±size/2)
  double size_y = 0.0;
  int grid_x = 0;              ///< points along x, >= 1
  int grid_y = 0;
  /// The grid points, row-major in y then x.
  std::vector<Vec3> GridPoints() const;
};

/// Nearest structure component to a point or sphere.
struct StructureDistance {
  double signed_distance = 0.0;  ///< centre to nearest component surface, m (negative inside)
  int component = -1;
};

class VertiportStructure {
 public:
  VertiportStructure() = default;
  VertiportStructure(std::vector<Component> components, std::vector<LandingPad> pads,
                     EntryRegion region);

  /// Loads and validates a vertiport file; throws io::ConfigError naming file, field and value.
  static VertiportStructure Load(const std::string& path);

  const std::vector<Component>& components() const { return components_; }
  const std::vector<LandingPad>& pads() const { return pads_; }
  const EntryRegion& region() const { return region_; }
  const std::vector<Vec3>& region_points() const { return region_points_; }
  /// Index of a component by name, -1 if none.
  int FindComponent(const std::string& name) const;

  /// Signed distance from a point to the nearest component surface, closed form.
  StructureDistance PointDistance(const Vec3& p) const;
  /// Sphere against every component, the nearest one reported (result.component).
  DistanceResult SphereDistance(const Sphere& sphere, const DistanceRequest& request = {}) const;

  /// Axis-aligned bounds of the whole structure, m.
  void Bounds(Vec3* lo, Vec3* hi) const;

 private:
  std::vector<Component> components_;
  std::vector<LandingPad> pads_;
  EntryRegion region_;
  std::vector<Vec3> region_points_;
};

/// Axis-aligned bounding box of one cylinder, m.
void CylinderBounds(const Cylinder& c, Vec3* lo, Vec3* hi);

/// Sphere against one component's solid (result.component left -1).
DistanceResult SphereShapeDistance(const Sphere& sphere, const Shape& shape,
                                   const DistanceRequest& request = {});

}  // namespace vp::geometry
