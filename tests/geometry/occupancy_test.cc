// StructureOccupancy against the closed-form distances it is built from: conservative (no
// voxel holding inflated structure is free), tight (occupied voxels hug the inflated
// structure), readable by OctoMap itself, and strict about its options and output path.

#include "geometry/occupancy.h"

#include "base/config_reader.h"
#include "base/rng.h"
#include "geometry/closed_form.h"
#include "geometry/vertiport_structure.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <ostream>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace vp::geometry {
namespace {

namespace fs = std::filesystem;

/// Rounding slack of the test's own distance comparisons, m.
constexpr double kSlack = 1e-7;

const VertiportStructure& Vertiport() {
  static const VertiportStructure structure = VertiportStructure::Load("data/vertiport.yaml");
  return structure;
}

/// No symmetry to hide a swapped axis or a sign error: oblique axes, off-centre, one part
/// below z = 0.
const VertiportStructure& Oblique() {
  static const VertiportStructure structure = [] {
    Component tilted{"tilted", ComponentKind::kFrame, {}};
    tilted.shape = Shape::Of({Vec3(0.7, -0.3, 1.1), Vec3(1.0, 2.0, 3.0).normalized(), 0.15, 0.8});
    Component low{"low", ComponentKind::kPad, {}};
    low.shape = Shape::Of({Vec3(-1.0, 0.5, -0.05), Vec3(1.0, 0.0, -0.2).normalized(), 0.1, 0.5});
    return VertiportStructure({tilted, low}, {}, {});
  }();
  return structure;
}

struct Case {
  double resolution;     ///< m
  double inflate;        ///< m
  bool oblique = false;  ///< Oblique() instead of the vertiport
};

std::string CaseLabel(const Case& c) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%sres%g_inflate%g", c.oblique ? "oblique_" : "",
                c.resolution, c.inflate);
  std::string label = buf;
  for (char& ch : label) {
    if (ch == '.') ch = 'p';
  }
  return label;
}

std::string CaseName(const ::testing::TestParamInfo<Case>& info) { return CaseLabel(info.param); }
void PrintTo(const Case& c, std::ostream* os) { *os << CaseLabel(c); }

std::string Format(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "(%.17g, %.17g, %.17g)", p.x(), p.y(), p.z());
  return buf;
}

/// A fresh directory for one test's files, removed with everything in it at scope exit.
class ScratchDir {
 public:
  explicit ScratchDir(const std::string& name)
      : path_(fs::path(::testing::TempDir()) /
              (name + "." + std::to_string(::getpid()))) {
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  std::set<std::string> Entries() const {
    std::set<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.insert(e.path().filename());
    return names;
  }

 private:
  fs::path path_;
};

class OccupancyTest : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override { Box(inflate(), &known_lo_, &known_hi_); }

  const VertiportStructure& structure() const {
    return GetParam().oblique ? Oblique() : Vertiport();
  }
  double resolution() const { return GetParam().resolution; }
  double inflate() const { return GetParam().inflate; }
  double diagonal() const { return std::sqrt(3.0) * resolution(); }
  /// The construction's voxel test: centre within inflate + half a diagonal.
  double threshold() const { return inflate() + 0.5 * diagonal(); }

  /// Built once per case: the finest case takes a noticeable fraction of a second.
  const StructureOccupancy& occupancy() const {
    static std::map<std::string, StructureOccupancy> cache;
    const std::string key = CaseLabel(GetParam());
    auto it = cache.find(key);
    if (it == cache.end()) {
      it = cache.emplace(key, StructureOccupancy(structure(), {resolution(), inflate()})).first;
    }
    return it->second;
  }

  double Distance(const Vec3& p) const { return structure().PointDistance(p).signed_distance; }

  /// Axis-aligned box of the whole structure, grown by `margin`.
  void Box(double margin, Vec3* lo, Vec3* hi) const {
    structure().Bounds(lo, hi);
    *lo -= Vec3::Constant(margin);
    *hi += Vec3::Constant(margin);
  }

  enum class Expect { kOccupied, kFree, kEither };
  /// What the documented construction makes of the voxel with integer indices `index`
  /// (floor(x / resolution) per axis): occupied if it meets the inflated structure's box and
  /// its centre passes the voxel test. kEither when rounding could decide either way.
  Expect Voxel(const Vec3& index) const {
    const double r = resolution();
    bool strictly_in = true, strictly_out = false;
    for (int a = 0; a < 3; ++a) {
      const double v_lo = index[a] * r, v_hi = v_lo + r;
      strictly_in &= v_hi > known_lo_[a] + kSlack && v_lo < known_hi_[a] - kSlack;
      strictly_out |= v_hi < known_lo_[a] - kSlack || v_lo > known_hi_[a] + kSlack;
    }
    const double d = Distance(((index.array() + 0.5) * r).matrix());
    if (strictly_out || d > threshold() + kSlack) return Expect::kFree;
    if (strictly_in && d < threshold() - kSlack) return Expect::kOccupied;
    return Expect::kEither;
  }

  Vec3 known_lo_, known_hi_;  ///< the inflated structure's box, m
};

Vec3 UniformIn(const Vec3& lo, const Vec3& hi, core::Rng* rng) {
  return {rng->Uniform(lo.x(), hi.x()), rng->Uniform(lo.y(), hi.y()), rng->Uniform(lo.z(), hi.z())};
}

/// A point at distance exactly `offset` from the solid cylinder: a random point of its side,
/// a cap or a rim, moved out along an outward normal there.
Vec3 PointNearSurface(const Cylinder& c, double offset, core::Rng* rng) {
  const Vec3 e1 = AnyPerpendicular(c.axis);
  const Vec3 e2 = c.axis.cross(e1);
  const double theta = rng->Uniform(0.0, 6.283185307179586);
  const Vec3 radial = std::cos(theta) * e1 + std::sin(theta) * e2;
  const double h = c.half_length();
  const double end = rng->Uniform() < 0.5 ? -1.0 : 1.0;
  switch (rng->Below(3)) {
    case 0:  // side
      return c.center + rng->Uniform(-h, h) * c.axis + (c.radius + offset) * radial;
    case 1:  // cap, area-uniform
      return c.center + (end * (h + offset)) * c.axis +
             (c.radius * std::sqrt(rng->Uniform())) * radial;
    default: {  // rim: any normal in the quarter circle between side and cap normals
      const double phi = rng->Uniform(0.0, 1.5707963267948966);
      const Vec3 normal = std::cos(phi) * radial + std::sin(phi) * end * c.axis;
      return c.center + end * h * c.axis + c.radius * radial + offset * normal;
    }
  }
}

// (a) Conservative: points inside, on, and within `inflate` of every component, including
// points exactly on the inflated surface, all fall in occupied voxels.
TEST_P(OccupancyTest, NoVoxelContainingInflatedStructureIsFree) {
  const StructureOccupancy& occ = occupancy();
  core::Rng rng(11);
  int checked = 0, missed = 0;
  std::string first_free;
  const auto check = [&](const Vec3& p) {
    ASSERT_LE(Distance(p), inflate() + 1e-12) << "test sample too far: " << Format(p);
    ++checked;
    if (!occ.IsOccupied(p) && missed++ == 0) {
      first_free = Format(p) + " at distance " + std::to_string(Distance(p));
    }
  };
  for (const Component& comp : structure().components()) {
    for (int i = 0; i < 3000; ++i) {
      check(PointNearSurface(comp.shape.cylinder, rng.Uniform(0.0, inflate()), &rng));
      check(PointNearSurface(comp.shape.cylinder, inflate(), &rng));
      check(PointNearSurface(comp.shape.cylinder, 0.0, &rng));
    }
    // Uniform over the inflated component's box, keeping points inside the inflated solid.
    Vec3 lo, hi;
    CylinderBounds(comp.shape.cylinder, &lo, &hi);
    lo -= Vec3::Constant(inflate());
    hi += Vec3::Constant(inflate());
    for (int kept = 0; kept < 3000;) {
      const Vec3 p = UniformIn(lo, hi, &rng);
      if (PointCylinderSignedDistance(p, comp.shape.cylinder) > inflate()) continue;
      check(p);
      ++kept;
    }
  }
  EXPECT_EQ(missed, 0) << missed << " of " << checked << " points within inflate = " << inflate()
                     << " m of the structure read as free; first: " << first_free;
}

// (b) Tight: every occupied voxel's centre is within one voxel diagonal of the inflated
// structure (the construction promises half a diagonal), and the lookup agrees with the tree.
TEST_P(OccupancyTest, OccupiedVoxelsHugTheInflatedStructure) {
  const StructureOccupancy& occ = occupancy();
  const std::vector<Vec3> centres = occ.OccupiedVoxelCenters();
  ASSERT_FALSE(centres.empty());
  EXPECT_EQ(centres.size(), occ.NumOccupiedVoxels());
  double worst = -std::numeric_limits<double>::infinity();
  Vec3 worst_centre = Vec3::Zero();
  int not_in_lookup = 0;
  for (const Vec3& c : centres) {
    const double excess = Distance(c) - inflate();
    if (excess > worst) {
      worst = excess;
      worst_centre = c;
    }
    if (!occ.IsOccupied(c)) ++not_in_lookup;
  }
  EXPECT_LE(worst, diagonal()) << "centre " << Format(worst_centre);
  EXPECT_LE(worst, 0.5 * diagonal() + kSlack) << "centre " << Format(worst_centre);
  EXPECT_EQ(not_in_lookup, 0) << "occupied tree voxels that IsOccupied reports free";
}

// The tree's occupied voxels are exactly those a brute-force scan of the voxel grid selects
// (up to voxels that rounding could put either way).
TEST_P(OccupancyTest, MatchesBruteForceVoxelScan) {
  const double r = resolution();
  Vec3 lo, hi;
  Box(inflate() + diagonal() + 2.0 * r, &lo, &hi);
  std::size_t must = 0, either = 0;
  const Vec3 first = (lo / r).array().floor().matrix(), last = (hi / r).array().floor().matrix();
  for (double k = first.z(); k <= last.z(); ++k) {
    for (double j = first.y(); j <= last.y(); ++j) {
      for (double i = first.x(); i <= last.x(); ++i) {
        const Expect e = Voxel({i, j, k});
        must += e == Expect::kOccupied;
        either += e == Expect::kEither;
      }
    }
  }
  EXPECT_GE(occupancy().NumOccupiedVoxels(), must);
  EXPECT_LE(occupancy().NumOccupiedVoxels(), must + either);
}

// IsOccupied looks up the right voxel: it matches the voxel test at the point's own voxel,
// over the whole airspace and densely around the structure.
TEST_P(OccupancyTest, LookupMatchesVoxelTestEverywhere) {
  const StructureOccupancy& occ = occupancy();
  core::Rng rng(12);
  Vec3 lo, hi;
  Box(inflate() + diagonal(), &lo, &hi);
  int mismatches = 0, occupied = 0;
  std::string first;
  for (int n = 0; n < 200000; ++n) {
    const Vec3 p = n % 2 ? UniformIn({-5, -5, 0}, {5, 5, 5}, &rng) : UniformIn(lo, hi, &rng);
    const Expect e = Voxel((p / resolution()).array().floor().matrix());
    if (e == Expect::kEither) continue;
    const bool expected = e == Expect::kOccupied;
    occupied += expected;
    if (occ.IsOccupied(p) != expected && mismatches++ == 0) first = Format(p);
  }
  EXPECT_GT(occupied, 1000) << "the samples hardly met the structure: the test is too weak";
  EXPECT_EQ(mismatches, 0) << "first mismatch at " << first;
}

// (c) Points farther than inflate + one diagonal from the structure are free: random ones,
// the pads' landing points and region A's grid, and points outside the known box.
TEST_P(OccupancyTest, FarPointsAreFree) {
  const StructureOccupancy& occ = occupancy();
  core::Rng rng(13);
  const double far = inflate() + diagonal();
  std::vector<Vec3> points = structure().region_points();
  for (const LandingPad& pad : structure().pads()) points.push_back(pad.landing_point);
  Vec3 lo, hi;
  Box(far, &lo, &hi);
  for (int n = 0; n < 100000; ++n) {
    points.push_back(n % 2 ? UniformIn({-5, -5, 0}, {5, 5, 5}, &rng) : UniformIn(lo, hi, &rng));
  }
  points.push_back({4.9, -4.9, 4.9});
  points.push_back({0.0, 0.0, -3.0});
  int checked = 0, occupied = 0;
  std::string first;
  for (const Vec3& p : points) {
    if (Distance(p) <= far) continue;
    ++checked;
    if (occ.IsOccupied(p) && occupied++ == 0) first = Format(p);
  }
  EXPECT_GT(checked, 50000);
  EXPECT_EQ(occupied, 0) << "first far point read as occupied: " << first;
  // A point that is nowhere cannot be cleared.
  EXPECT_TRUE(occ.IsOccupied(Vec3(std::nan(""), 0.0, 1.0)));
}

/// Occupied voxels of an OctoMap tree at full resolution, pruned leaves expanded.
std::size_t CountOccupiedVoxels(const octomap::OcTree& tree) {
  std::size_t count = 0;
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const std::size_t n = std::size_t{1} << (tree.getTreeDepth() - it.getDepth());
    count += n * n * n;
  }
  return count;
}

/// Inner nodes whose eight children are leaves of equal occupancy: prune() would merge them.
int CountPrunableNodes(const octomap::OcTree& tree) {
  int prunable = 0;
  for (auto it = tree.begin_tree(), end = tree.end_tree(); it != end; ++it) {
    if (it.isLeaf()) continue;
    const octomap::OcTreeNode* node = &*it;
    bool mergeable = tree.nodeChildExists(node, 0);
    const bool first_occupied = mergeable && tree.isNodeOccupied(tree.getNodeChild(node, 0));
    for (unsigned i = 0; i < 8 && mergeable; ++i) {
      mergeable = tree.nodeChildExists(node, i) &&
                  !tree.nodeHasChildren(tree.getNodeChild(node, i)) &&
                  tree.isNodeOccupied(tree.getNodeChild(node, i)) == first_occupied;
    }
    prunable += mergeable;
  }
  return prunable;
}

// (d) The .bt file reads back in OctoMap with the same resolution and the same occupied
// voxels; inside the known box every voxel is known, beyond it space is unknown.
TEST_P(OccupancyTest, WrittenFileReadsBackInOctoMap) {
  const StructureOccupancy& occ = occupancy();
  ScratchDir dir("occupancy_test_" + CaseLabel(GetParam()));
  const std::string path = (dir.path() / "structure.bt").string();
  occ.WriteBinary(path);
  EXPECT_EQ(dir.Entries(), std::set<std::string>{"structure.bt"}) << "temporary left behind";

  octomap::OcTree back(1.0);
  ASSERT_TRUE(back.readBinary(path));
  EXPECT_DOUBLE_EQ(back.getResolution(), resolution());
  EXPECT_EQ(CountOccupiedVoxels(back), occ.NumOccupiedVoxels());
  int lost = 0;
  for (const Vec3& c : occ.OccupiedVoxelCenters()) {
    const octomap::OcTreeNode* node = back.search(c.x(), c.y(), c.z());
    if (node == nullptr || !back.isNodeOccupied(node)) ++lost;
  }
  EXPECT_EQ(lost, 0) << "occupied voxels missing from the file";
  EXPECT_EQ(CountPrunableNodes(back), 0) << "the file holds an unpruned tree";

  core::Rng rng(14);
  Vec3 lo, hi;
  Box(inflate(), &lo, &hi);
  int unknown = 0, disagree = 0;
  for (int n = 0; n < 20000; ++n) {
    const Vec3 p = UniformIn(lo, hi, &rng);
    const octomap::OcTreeNode* node = back.search(p.x(), p.y(), p.z());
    if (node == nullptr) {
      ++unknown;
    } else if (back.isNodeOccupied(node) != occ.IsOccupied(p)) {
      ++disagree;
    }
  }
  EXPECT_EQ(unknown, 0) << "voxels of the inflated structure's box missing from the file";
  EXPECT_EQ(disagree, 0);
  EXPECT_EQ(back.search(4.0, 4.0, 4.0), nullptr) << "far space should be unknown (free)";
}

INSTANTIATE_TEST_SUITE_P(Resolutions, OccupancyTest,
                         ::testing::Values(Case{0.05, 0.2}, Case{0.1, 0.0}, Case{0.02, 0.1},
                                           Case{1.0 / 30.0, 0.05}, Case{0.05, 0.2, true},
                                           Case{0.03, 0.0, true}),
                         CaseName);

// Pruning only merges equal siblings: the full-resolution count cannot depend on it, and
// a larger inflation can only add voxels.
TEST(StructureOccupancyTest, MoreInflationOccupiesMore) {
  const StructureOccupancy thin(Vertiport(), {0.05, 0.0});
  const StructureOccupancy thick(Vertiport(), {0.05, 0.2});
  EXPECT_LT(thin.NumOccupiedVoxels(), thick.NumOccupiedVoxels());
  for (const Vec3& c : thin.OccupiedVoxelCenters()) {
    ASSERT_TRUE(thick.IsOccupied(c)) << Format(c);
  }
  EXPECT_DOUBLE_EQ(thick.options().resolution, 0.05);
  EXPECT_DOUBLE_EQ(thick.options().inflate, 0.2);
}

// A structure without components occupies nothing, and its empty tree still round-trips.
TEST(StructureOccupancyTest, EmptyStructureIsFreeEverywhere) {
  const StructureOccupancy occ(VertiportStructure(), {0.05, 0.2});
  EXPECT_EQ(occ.NumOccupiedVoxels(), 0u);
  EXPECT_TRUE(occ.OccupiedVoxelCenters().empty());
  EXPECT_FALSE(occ.IsOccupied(Vec3(0.0, 0.0, 0.0)));
  ScratchDir dir("occupancy_test_empty");
  const std::string path = (dir.path() / "empty.bt").string();
  occ.WriteBinary(path);
  octomap::OcTree back(1.0);
  ASSERT_TRUE(back.readBinary(path));
  EXPECT_EQ(back.size(), 0u);
  EXPECT_DOUBLE_EQ(back.getResolution(), 0.05);
}

/// Expects construction to throw ConfigError whose message contains every one of `words`.
void ExpectConfigError(const OccupancyOptions& options, const std::vector<std::string>& words) {
  try {
    StructureOccupancy occ(Vertiport(), options);
    ADD_FAILURE() << "no error for resolution " << options.resolution << ", inflate "
                  << options.inflate;
  } catch (const io::ConfigError& e) {
    for (const std::string& w : words) {
      EXPECT_NE(std::string(e.what()).find(w), std::string::npos)
          << "message '" << e.what() << "' does not mention '" << w << "'";
    }
  }
}

// (e) Invalid options are configuration errors that name the option and its value.
TEST(StructureOccupancyTest, InvalidOptionsThrowConfigErrorNamingTheOption) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ExpectConfigError({0.0, 0.2}, {"resolution", "value 0 "});
  ExpectConfigError({-0.05, 0.2}, {"resolution", "-0.05"});
  ExpectConfigError({nan, 0.2}, {"resolution", "nan"});
  ExpectConfigError({inf, 0.2}, {"resolution", "inf"});
  ExpectConfigError({0.05, -0.1}, {"inflate", "-0.1"});
  ExpectConfigError({0.05, nan}, {"inflate", "nan"});
  ExpectConfigError({0.05, inf}, {"inflate", "inf"});
  // Valid numbers the OcTree cannot represent, or that would need billions of voxels.
  ExpectConfigError({1e-4, 0.2}, {"resolution", "0.0001"});
  ExpectConfigError({1e-300, 0.2}, {"resolution", "1e-300"});
  ExpectConfigError({0.05, 1e9}, {"inflate", "1e+09"});
}

// (f) An unwritable path throws an error naming it and leaves no file, not even a temporary.
TEST(StructureOccupancyTest, UnwritablePathThrowsAndLeavesNothing) {
  const StructureOccupancy occ(Vertiport(), {0.1, 0.0});
  ScratchDir dir("occupancy_test_unwritable");
  { std::ofstream(dir.path() / "blocker") << "a file, not a directory\n"; }
  fs::create_directory(dir.path() / "subdir");
  const std::set<std::string> before = dir.Entries();

  for (const fs::path& path : {dir.path() / "blocker" / "out.bt", dir.path() / "missing" / "out.bt",
                               dir.path() / "subdir"}) {
    try {
      occ.WriteBinary(path.string());
      ADD_FAILURE() << "writing " << path << " did not fail";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
    }
    EXPECT_EQ(dir.Entries(), before) << "after writing " << path;
  }
  EXPECT_TRUE(fs::is_empty(dir.path() / "subdir"));
}

}  // namespace
}  // namespace vp::geometry
