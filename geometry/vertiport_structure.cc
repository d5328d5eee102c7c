#include "geometry/vertiport_structure.h"

#include "base/config_reader.h"

#include <cmath>
#include <limits>
#include <set>

namespace vp::geometry {
namespace {

// Coordinates and sizes beyond 10 km are typos, and their squares would overflow nothing yet
// lose every digit of the millimetre-scale clearances the simulator compares.
constexpr double kMaxExtent = 1e4;

void CheckExtent(const io::MapReader& r, const std::string& key, const Vec3& p) {
  if (!(p.cwiseAbs().maxCoeff() <= kMaxExtent)) r.Fail(key, "coordinates must be within 1e4 m of the origin");
}

}  // namespace

const char* ToString(ComponentKind kind) {
  switch (kind) {
    case ComponentKind::kPad: return "pad";
    case ComponentKind::kFrame: return "frame";
    case ComponentKind::kSpine: return "spine";
    case ComponentKind::kBase: return "base";
  }
  return "?";
}

namespace {

// The YAML keys of each shape kind, after `shape:` (absent: cylinder).
Shape ReadShape(io::MapReader& c) {
  std::string kind = "cylinder";
  c.Read("shape", &kind);
  Shape shape;
  if (kind == ToString(ShapeKind::kCylinder)) {
    shape.kind = ShapeKind::kCylinder;
    Cylinder& cyl = shape.cylinder;
    c.Require("center", &cyl.center);
    CheckExtent(c, "center", cyl.center);
    Vec3 axis;
    c.Require("axis", &axis);
    if (!(axis.norm() > 1e-12)) c.Fail("axis", "zero-length axis");
    cyl.axis = axis.normalized();
    c.Require("radius", &cyl.radius, io::Bound::kPositive);
    c.Require("length", &cyl.length, io::Bound::kPositive);
    if (cyl.radius > kMaxExtent) c.Fail("radius", "value must be <= 1e4 m");
    if (cyl.length > kMaxExtent) c.Fail("length", "value must be <= 1e4 m");
  } else {
    c.Fail("shape", "value '" + kind + "' must be one of cylinder");
  }
  return shape;
}

}  // namespace

std::vector<Vec3> EntryRegion::GridPoints() const {
  std::vector<Vec3> points;
  points.reserve(static_cast<std::size_t>(grid_x) * grid_y);
  for (int j = 0; j < grid_y; ++j) {
    for (int i = 0; i < grid_x; ++i) {
      const double fx = grid_x > 1 ? double(i) / (grid_x - 1) - 0.5 : 0.0;
      const double fy = grid_y > 1 ? double(j) / (grid_y - 1) - 0.5 : 0.0;
      points.push_back(center + Vec3(fx * size_x, fy * size_y, 0.0));
    }
  }
  return points;
}

VertiportStructure::VertiportStructure(std::vector<Component> components,
                                       std::vector<LandingPad> pads, EntryRegion region)
    : components_(std::move(components)),
      pads_(std::move(pads)),
      region_(region),
      region_points_(region_.GridPoints()) {}

VertiportStructure VertiportStructure::Load(const std::string& path) {
  using io::Bound;
  io::MapReader top(io::LoadYamlFile(path), path);

  std::vector<Component> components;
  std::set<std::string> names;
  const ComponentKind kinds[] = {ComponentKind::kPad, ComponentKind::kFrame,
                                 ComponentKind::kSpine, ComponentKind::kBase};
  for (io::MapReader& c : top.ChildList("components")) {
    Component comp;
    c.Require("name", &comp.name);
    if (comp.name.empty() || comp.name.find_first_of(" \t,\"") != std::string::npos) {
      c.Fail("name", "value '" + comp.name + "' must be non-empty without spaces, commas or quotes");
    }
    if (!names.insert(comp.name).second) c.Fail("name", "duplicate component name '" + comp.name + "'");
    std::string kind;
    c.Require("kind", &kind);
    bool known = false;
    for (ComponentKind k : kinds) {
      if (kind == ToString(k)) {
        comp.kind = k;
        known = true;
      }
    }
    if (!known) c.Fail("kind", "value '" + kind + "' must be one of pad, frame, spine, base");
    comp.shape = ReadShape(c);
    c.Finish();
    components.push_back(std::move(comp));
  }
  if (components.empty()) top.Fail("components", "at least one component is required");

  std::vector<LandingPad> pads;
  std::set<int> pad_components;
  for (io::MapReader& p : top.ChildList("landing_points")) {
    std::string pad_name;
    LandingPad pad;
    p.Require("pad", &pad_name);
    for (std::size_t i = 0; i < components.size(); ++i) {
      if (components[i].name == pad_name) pad.component = static_cast<int>(i);
    }
    if (pad.component < 0) p.Fail("pad", "value '" + pad_name + "' names no component");
    if (components[pad.component].kind != ComponentKind::kPad) {
      p.Fail("pad", "value '" + pad_name + "' is a " + ToString(components[pad.component].kind) +
                        ", not a pad");
    }
    if (!pad_components.insert(pad.component).second) {
      p.Fail("pad", "value '" + pad_name + "' has two landing points");
    }
    p.Require("point", &pad.landing_point);
    CheckExtent(p, "point", pad.landing_point);
    p.Finish();
    pads.push_back(pad);
  }

  EntryRegion region;
  io::MapReader r = top.Child("region_a");
  r.Require("center", &region.center);
  r.Require("size_x", &region.size_x, Bound::kNonNegative);
  r.Require("size_y", &region.size_y, Bound::kNonNegative);
  r.Require("grid_x", &region.grid_x, 1, 1000);
  r.Require("grid_y", &region.grid_y, 1, 1000);
  CheckExtent(r, "center", region.center);
  if (region.size_x > kMaxExtent) r.Fail("size_x", "value must be <= 1e4 m");
  if (region.size_y > kMaxExtent) r.Fail("size_y", "value must be <= 1e4 m");
  // Every UAV is promised its own start point: a grid of several points needs room to spread.
  if (region.grid_x > 1 && !(region.size_x > 0.0)) {
    r.Fail("size_x", "value 0 with grid_x " + std::to_string(region.grid_x) +
                         " puts distinct grid points at one place; must be > 0");
  }
  if (region.grid_y > 1 && !(region.size_y > 0.0)) {
    r.Fail("size_y", "value 0 with grid_y " + std::to_string(region.grid_y) +
                         " puts distinct grid points at one place; must be > 0");
  }
  r.Finish();
  top.Finish();

  VertiportStructure s(std::move(components), std::move(pads), region);
  // A mission point inside the structure would make every mission fail at once.
  for (std::size_t i = 0; i < s.pads_.size(); ++i) {
    const StructureDistance d = s.PointDistance(s.pads_[i].landing_point);
    if (d.signed_distance <= 0.0) {
      throw io::ConfigError(path + ": landing_points[" + std::to_string(i) +
                            "].point: lies inside component '" +
                            s.components_[d.component].name + "'");
    }
  }
  for (std::size_t i = 0; i < s.region_points_.size(); ++i) {
    const StructureDistance d = s.PointDistance(s.region_points_[i]);
    if (d.signed_distance <= 0.0) {
      const Vec3& q = s.region_points_[i];
      throw io::ConfigError(path + ": region_a: grid point " + std::to_string(i) + " (" +
                            std::to_string(q.x()) + ", " + std::to_string(q.y()) + ", " +
                            std::to_string(q.z()) + ") lies inside component '" +
                            s.components_[d.component].name + "'");
    }
  }
  return s;
}

int VertiportStructure::FindComponent(const std::string& name) const {
  for (std::size_t i = 0; i < components_.size(); ++i) {
    if (components_[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

StructureDistance VertiportStructure::PointDistance(const Vec3& p) const {
  StructureDistance best;
  best.signed_distance = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < components_.size(); ++i) {
    const double d = SignedDistance(p, components_[i].shape);
    // `best.component < 0`: the first component is the answer until a nearer one is found,
    // so an overflowing (inf) or NaN distance can never leave the index at -1.
    if (best.component < 0 || d < best.signed_distance) {
      best.signed_distance = d;
      best.component = static_cast<int>(i);
    }
  }
  return best;
}

DistanceResult VertiportStructure::SphereDistance(const Sphere& sphere,
                                                  const DistanceRequest& request) const {
  const StructureDistance nearest = PointDistance(sphere.center);
  DistanceResult out;
  if (nearest.component < 0) {
    out.distance = std::numeric_limits<double>::infinity();
    out.center_gap = out.distance;
    return out;
  }
  out = SphereShapeDistance(sphere, components_[nearest.component].shape, request);
  out.component = nearest.component;
  return out;
}

void CylinderBounds(const Cylinder& c, Vec3* lo, Vec3* hi) {
  // Extent along each world axis: h |u_i| + r sqrt(1 - u_i^2).
  const double h = c.half_length();
  for (int i = 0; i < 3; ++i) {
    const double ui = c.axis[i];
    const double e = h * std::abs(ui) + c.radius * std::sqrt(std::max(0.0, 1.0 - ui * ui));
    (*lo)[i] = c.center[i] - e;
    (*hi)[i] = c.center[i] + e;
  }
}

DistanceResult SphereShapeDistance(const Sphere& sphere, const Shape& shape,
                                   const DistanceRequest& request) {
  switch (shape.kind) {
    case ShapeKind::kCylinder: return SphereCylinderDistance(sphere, shape.cylinder, request);
  }
  return {};
}

void VertiportStructure::Bounds(Vec3* lo, Vec3* hi) const {
  *lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  *hi = -*lo;
  for (const Component& c : components_) {
    Vec3 l, h;
    ShapeBounds(c.shape, &l, &h);
    *lo = lo->cwiseMin(l);
    *hi = hi->cwiseMax(h);
  }
}

}  // namespace vp::geometry
