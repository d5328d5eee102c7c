#include "geometry/fcl_backend.h"

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

namespace vp::geometry {
namespace {

// For sphere-cylinder and sphere-sphere pairs both FCL 0.7 solvers dispatch the unsigned
// distance and the intersection test (whose contact depth is the penetration) to closed forms,
// detail::sphereCylinderDistance and detail::sphereCylinderIntersect. They differ once
// DistanceRequest::enable_signed_distance is set: GST_LIBCCD then runs libccd's GJK/EPA on
// the pair (measured here: errors up to 2.4e-2 m on separated and 1e-6 m on penetrating
// sphere-cylinder pairs, ~10 us per query), GST_INDEP the closed forms, which
// SignedPairDistance reproduces. So GST_INDEP.
constexpr fcl::GJKSolverType kSolver = fcl::GST_INDEP;

// Broadphase pruning visits a subtree only if its AABB distance is strictly below the value a
// callback hands back. AABB distances are 0 for every overlapping box, so with penetrating
// (negative) distances a bare max(0, d) would prune exactly the boxes that still matter; the
// slack also absorbs rounding in FCL's AABB distance.
constexpr double kPruneSlack = 1e-9;

fcl::Transform3d SpherePose(const Vec3& center) {
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.translation() = center;
  return X;
}

// fcl::Cylinder is centred on its frame origin with its axis along local z. The rotation's
// columns are an orthonormal basis (e1, e2, u) built by cross products: for world-axis
// cylinders every entry is exactly 0 or ±1 (a quaternion from FromTwoVectors is not), so
// FCL's frame change adds no rounding there.
fcl::Transform3d CylinderPose(const Cylinder& c) {
  const Vec3 u = c.axis.normalized();
  const Vec3 e1 = AnyPerpendicular(u);
  fcl::Transform3d X = fcl::Transform3d::Identity();
  X.linear().col(0) = e1;
  X.linear().col(1) = u.cross(e1);
  X.linear().col(2) = u;
  X.translation() = c.center;
  return X;
}

bool AllFinite(const DistanceResult& r, bool with_points) {
  if (!std::isfinite(r.distance)) return false;
  return !with_points || (r.nearest_on_sphere.allFinite() && r.nearest_on_shape.allFinite());
}

/// Signed distance between a sphere (o1) and another shape (o2) through FCL; false on any FCL
/// failure. `sphere_radius` turns the surface distance into the centre gap.
///
/// This is what fcl::distance does with DistanceRequest::enable_signed_distance for a
/// non-libccd solver (an unsigned distance, then collide() and the deepest contact for
/// penetrating pairs), done here by hand because that path aborts in Debian's libfcl 0.7.0,
/// which is built with assertions: it starts the search for the deepest contact at
/// numeric_limits::min() > 0 and asserts one was found, so an exactly touching pair (depth 0)
/// fails `index != static_cast<std::size_t>(-1)` (fcl issue #541, fix in PR #544).
bool SignedPairDistance(const fcl::CollisionGeometryd& sphere, const fcl::Transform3d& X_WS,
                        double sphere_radius, const fcl::CollisionGeometryd& other,
                        const fcl::Transform3d& X_WO, bool nearest_points, DistanceResult* out) {
  // FCL turns non-finite poses into finite garbage, so they are failures before FCL sees them.
  if (!X_WS.matrix().allFinite() || !X_WO.matrix().allFinite() || !std::isfinite(sphere_radius)) {
    return false;
  }
  try {
    fcl::DistanceRequestd request(nearest_points);
    request.gjk_solver_type = kSolver;
    fcl::DistanceResultd result;
    fcl::distance(&sphere, X_WS, &other, X_WO, request, result);
    if (result.min_distance >= 0.0) {
      out->distance = result.min_distance;
      out->nearest_on_sphere = result.nearest_points[0];
      out->nearest_on_shape = result.nearest_points[1];
    } else {
      // Not separated (FCL says -1): the contact's depth is the penetration. Its pos lies
      // halfway between the shape's surface and the sphere's deepest point, and its normal
      // points from o1 (the sphere) into o2, which gives both surface points.
      fcl::CollisionRequestd creq(1, true);
      creq.gjk_solver_type = kSolver;
      fcl::CollisionResultd cres;
      fcl::collide(&sphere, X_WS, &other, X_WO, creq, cres);
      if (cres.numContacts() == 0) return false;  // distance and collision tests disagree
      const fcl::Contactd& c = cres.getContact(0);
      out->distance = -c.penetration_depth;
      const Vec3 half = 0.5 * c.penetration_depth * c.normal;
      out->nearest_on_sphere = c.pos + half;
      out->nearest_on_shape = c.pos - half;
    }
  } catch (const std::exception&) {
    return false;
  }
  out->center_gap = std::max(0.0, out->distance + sphere_radius);
  return AllFinite(*out, nearest_points);
}

}  // namespace

FclDistanceResult FclSphereCylinderDistance(const Sphere& sphere, const Cylinder& cylinder,
                                            const DistanceRequest& request) {
  FclDistanceResult out;
  if (!std::isfinite(cylinder.radius) || !std::isfinite(cylinder.length)) {
    out.ok = false;
    return out;
  }
  try {
    const fcl::Sphered s(sphere.radius);
    const fcl::Cylinderd c(cylinder.radius, cylinder.length);
    out.ok = SignedPairDistance(s, SpherePose(sphere.center), sphere.radius, c,
                                CylinderPose(cylinder), request.enable_nearest_points,
                                &out.result);
  } catch (const std::exception&) {
    out.ok = false;
  }
  return out;
}

struct FclScene::Impl {
  // Each FCL object's user data points at its index here (component or sphere id), so
  // callbacks know what they were handed. Components first; never resized after setup.
  std::vector<int> ids;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> components;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> spheres;
  std::vector<double> radii;
  std::vector<Cylinder> shapes;  // closed-form fallback, see ContactsWithin
  fcl::DynamicAABBTreeCollisionManagerd structure_manager;
  fcl::DynamicAABBTreeCollisionManagerd sphere_manager;

  static int Id(const fcl::CollisionObjectd* o) {
    return *static_cast<const int*>(o->getUserData());
  }

  /// Sphere `id` against component `k`; false if FCL failed.
  bool SphereComponent(int id, int k, bool nearest_points, DistanceResult* out) const {
    const fcl::CollisionObjectd& s = *spheres[id];
    const fcl::CollisionObjectd& c = *components[k];
    return SignedPairDistance(*s.collisionGeometry(), s.getTransform(), radii[id],
                              *c.collisionGeometry(), c.getTransform(), nearest_points, out);
  }

  bool SphereSphere(int i, int j, DistanceResult* out) const {
    const fcl::CollisionObjectd& a = *spheres[i];
    const fcl::CollisionObjectd& b = *spheres[j];
    return SignedPairDistance(*a.collisionGeometry(), a.getTransform(), radii[i],
                              *b.collisionGeometry(), b.getTransform(), false, out);
  }
};

FclScene::FclScene(const VertiportStructure& structure, const std::vector<double>& sphere_radii)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  const std::vector<Component>& comps = structure.components();
  m.ids.resize(comps.size() + sphere_radii.size());
  m.radii = sphere_radii;
  for (std::size_t k = 0; k < comps.size(); ++k) {
    // FCL is a validation backend for the cylinder kernel (geometry_exact); other shapes have
    // no FCL counterpart here.
    if (comps[k].shape.kind != ShapeKind::kCylinder) {
      throw std::invalid_argument("FclScene: component '" + comps[k].name + "' is a " +
                                  ToString(comps[k].shape.kind) + ", FCL models cylinders only");
    }
    const Cylinder& c = comps[k].shape.cylinder;
    m.shapes.push_back(c);
    auto obj = std::make_unique<fcl::CollisionObjectd>(
        std::make_shared<fcl::Cylinderd>(c.radius, c.length), CylinderPose(c));
    m.ids[k] = static_cast<int>(k);
    obj->setUserData(&m.ids[k]);
    m.structure_manager.registerObject(obj.get());
    m.components.push_back(std::move(obj));
  }
  for (std::size_t i = 0; i < sphere_radii.size(); ++i) {
    auto obj = std::make_unique<fcl::CollisionObjectd>(
        std::make_shared<fcl::Sphered>(sphere_radii[i]), SpherePose(Vec3::Zero()));
    int& tag = m.ids[comps.size() + i];
    tag = static_cast<int>(i);
    obj->setUserData(&tag);
    m.sphere_manager.registerObject(obj.get());
    m.spheres.push_back(std::move(obj));
  }
  m.structure_manager.setup();
  m.sphere_manager.setup();
}

FclScene::~FclScene() = default;
FclScene::FclScene(FclScene&&) noexcept = default;
FclScene& FclScene::operator=(FclScene&&) noexcept = default;

int FclScene::num_spheres() const { return static_cast<int>(impl_->spheres.size()); }

void FclScene::SetSpherePosition(int id, const Vec3& center) {
  fcl::CollisionObjectd& s = *impl_->spheres.at(id);
  s.setTranslation(center);
  s.computeAABB();
}

void FclScene::Update() { impl_->sphere_manager.update(); }

FclDistanceResult FclScene::SphereToStructure(int id, const DistanceRequest& request) const {
  const Impl& m = *impl_;
  struct NearestSearch {
    const Impl* scene;
    int sphere;
    int best = -1;
    double best_distance = std::numeric_limits<double>::infinity();
    bool failed = false;
  } search{&m, id};
  // The tree calls back with (tree object, query object); `dist` bounds what it visits next.
  auto callback = [](fcl::CollisionObjectd* component, fcl::CollisionObjectd*, void* data,
                     double& dist) {
    auto* s = static_cast<NearestSearch*>(data);
    const int k = Impl::Id(component);
    DistanceResult r;
    if (!s->scene->SphereComponent(s->sphere, k, false, &r)) {
      s->failed = true;
    } else if (r.distance < s->best_distance) {
      s->best_distance = r.distance;
      s->best = k;
    }
    dist = std::max(s->best_distance, 0.0) + kPruneSlack;
    return false;  // never stop early: the first touching component need not be the nearest
  };
  m.structure_manager.distance(m.spheres.at(id).get(), &search, callback);
  FclDistanceResult out;
  if (search.best < 0) {
    out.ok = false;
    return out;
  }
  if (request.enable_nearest_points) {
    out.ok = m.SphereComponent(id, search.best, true, &out.result);
  } else {
    out.result.distance = search.best_distance;
    out.result.center_gap = std::max(0.0, search.best_distance + m.radii[id]);
  }
  out.ok = out.ok && !search.failed;
  out.result.component = search.best;
  return out;
}

std::vector<FclScene::Contact> FclScene::ContactsWithin(double margin) const {
  const Impl& m = *impl_;
  std::vector<Contact> contacts;
  // Handing back a constant bound makes the tree visit exactly the pairs whose AABBs are
  // closer than the margin: a superset of the pairs whose shapes are.
  struct ContactSearch {
    const Impl* scene;
    double margin;
    double bound;
    std::vector<Contact>* contacts;
    int sphere = -1;  // the query sphere of a sphere-structure search
  } search{&m, margin, std::max(margin, 0.0) + kPruneSlack, &contacts};

  auto structure_callback = [](fcl::CollisionObjectd* component, fcl::CollisionObjectd*,
                               void* data, double& dist) {
    auto* s = static_cast<ContactSearch*>(data);
    const int k = Impl::Id(component);
    DistanceResult r;
    if (!s->scene->SphereComponent(s->sphere, k, false, &r)) {
      // FCL failed on this pair: use the closed form so a contact is never silently lost.
      const Sphere sphere{s->scene->spheres[s->sphere]->getTranslation(),
                          s->scene->radii[s->sphere]};
      r = SphereCylinderDistance(sphere, s->scene->shapes[k], {false});
    }
    if (r.distance <= s->margin) s->contacts->push_back({s->sphere, -1, k, r.distance});
    dist = s->bound;
    return false;
  };
  for (int i = 0; i < num_spheres(); ++i) {
    search.sphere = i;
    m.structure_manager.distance(m.spheres[i].get(), &search, structure_callback);
  }

  auto sphere_callback = [](fcl::CollisionObjectd* a, fcl::CollisionObjectd* b, void* data,
                            double& dist) {
    auto* s = static_cast<ContactSearch*>(data);
    int i = Impl::Id(a);
    int j = Impl::Id(b);
    if (i > j) std::swap(i, j);
    DistanceResult r;
    if (!s->scene->SphereSphere(i, j, &r)) {
      r = SphereSphereDistance({s->scene->spheres[i]->getTranslation(), s->scene->radii[i]},
                               {s->scene->spheres[j]->getTranslation(), s->scene->radii[j]},
                               {false});
    }
    if (r.distance <= s->margin) s->contacts->push_back({i, j, -1, r.distance});
    dist = s->bound;
    return false;
  };
  m.sphere_manager.distance(&search, sphere_callback);

  std::sort(contacts.begin(), contacts.end(), [](const Contact& x, const Contact& y) {
    return std::tie(x.sphere, x.other, x.component) < std::tie(y.sphere, y.other, y.component);
  });
  return contacts;
}

}  // namespace vp::geometry
