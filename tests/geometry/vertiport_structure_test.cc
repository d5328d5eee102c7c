// The vertiport structure: data/vertiport.yaml as SPEC section 2 describes it, nearest
// components at known points, and every configuration error with its message.

#include "geometry/vertiport_structure.h"

#include "base/config_reader.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <string>

namespace vp::geometry {
namespace {

constexpr double kTol = 1e-12;

class VertiportFileTest : public testing::Test {
 protected:
  static void SetUpTestSuite() { vp_ = new VertiportStructure(VertiportStructure::Load(kPath)); }
  static void TearDownTestSuite() { delete vp_; }
  static constexpr const char* kPath = "data/vertiport.yaml";
  static const VertiportStructure* vp_;
};
const VertiportStructure* VertiportFileTest::vp_ = nullptr;

TEST_F(VertiportFileTest, HasTheSpecComponentsPadsAndGrid) {
  ASSERT_EQ(vp_->components().size(), 14u);
  ASSERT_EQ(vp_->pads().size(), 8u);
  ASSERT_EQ(vp_->region_points().size(), 16u);
  int pads = 0;
  for (const Component& c : vp_->components()) pads += c.kind == ComponentKind::kPad;
  EXPECT_EQ(pads, 8);

  const Component& spine = vp_->components()[vp_->FindComponent("spine")];
  EXPECT_EQ(spine.shape.cylinder.center, Vec3(0, 0, 0.8));
  EXPECT_EQ(spine.shape.cylinder.radius, 0.1);
  EXPECT_EQ(spine.shape.cylinder.length, 1.6);
  const Component& frame = vp_->components()[vp_->FindComponent("frame_upper_y")];
  EXPECT_EQ(frame.shape.cylinder.axis, Vec3::UnitY());
  EXPECT_EQ(vp_->FindComponent("no_such_component"), -1);

  // Landing points 0.5 m above each pad's top cap: z = 0.9 (lower) and 2.0 (upper).
  for (const LandingPad& pad : vp_->pads()) {
    const Cylinder& c = vp_->components()[pad.component].shape.cylinder;
    EXPECT_EQ(vp_->components()[pad.component].kind, ComponentKind::kPad);
    EXPECT_NEAR(pad.landing_point.z() - (c.center.z() + c.half_length()), 0.5, kTol);
    EXPECT_NEAR((pad.landing_point - c.center).head<2>().norm(), 0.0, kTol);
    EXPECT_GT(vp_->PointDistance(pad.landing_point).signed_distance, 0.0);
  }
  // Grid: x, y in {-1.5, -0.5, 0.5, 1.5}, z = 4.5, row-major in y then x.
  EXPECT_EQ(vp_->region_points().front(), Vec3(-1.5, -1.5, 4.5));
  EXPECT_EQ(vp_->region_points()[1], Vec3(-0.5, -1.5, 4.5));
  EXPECT_EQ(vp_->region_points().back(), Vec3(1.5, 1.5, 4.5));
  for (const Vec3& p : vp_->region_points()) {
    EXPECT_EQ(p.z(), 4.5);
    EXPECT_NEAR(std::abs(std::fmod(p.x() + 1.5, 1.0)), 0.0, kTol);
  }
}

TEST_F(VertiportFileTest, NearestComponentsAtKnownPoints) {
  struct Case {
    Vec3 p;
    const char* component;
    double signed_distance;
  };
  const Case cases[] = {
      {{1.05, 0.05, 1.55}, "pad_upper_px", 0.05},   // just above the upper +x pad
      {{1.05, 0.05, 0.45}, "pad_lower_px", 0.05},   // just above the lower +x pad
      {{-1.05, 0.05, 1.25}, "pad_upper_nx", 0.05},  // just below the upper -x pad
      {{0.0, 0.0, 2.0}, "spine", 0.4},              // above the spine's top
      {{0.5, 0.3, 1.4}, "frame_upper_x", 0.2},      // beside the upper x frame
      {{0.2, 0.0, -0.5}, "base", 0.5},              // below the base
      {{0.5, 0.0, 0.3}, "frame_lower_x", -0.1},     // inside the lower x frame, on its axis
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.component);
    const StructureDistance d = vp_->PointDistance(c.p);
    ASSERT_GE(d.component, 0);
    EXPECT_EQ(vp_->components()[d.component].name, c.component);
    EXPECT_NEAR(d.signed_distance, c.signed_distance, kTol);
  }
  const DistanceResult s = vp_->SphereDistance({{1.05, 0.05, 1.55}, 0.1});
  EXPECT_EQ(vp_->components()[s.component].name, "pad_upper_px");
  EXPECT_NEAR(s.distance, -0.05, kTol);
  EXPECT_NEAR(s.center_gap, 0.05, kTol);
  EXPECT_NEAR(s.nearest_on_shape.z(), 1.5, kTol);
}

TEST_F(VertiportFileTest, BoundsEncloseEveryComponent) {
  Vec3 lo, hi;
  vp_->Bounds(&lo, &hi);
  EXPECT_LE((lo - Vec3(-1.2, -1.2, 0.0)).norm(), kTol);
  EXPECT_LE((hi - Vec3(1.2, 1.2, 1.6)).norm(), kTol);
}

/// A small valid vertiport; the error tests each break one thing in it.
const std::string kValid = R"(components:
  - {name: pad_a, kind: pad, center: [0, 0, 0.3], axis: [0, 0, 1], radius: 0.2, length: 0.2}
  - {name: spine, kind: spine, center: [2, 0, 0.8], axis: [0, 0, 1], radius: 0.1, length: 1.6}
landing_points:
  - {pad: pad_a, point: [0, 0, 0.9]}
region_a: {center: [0, 0, 4.5], size_x: 3.0, size_y: 3.0, grid_x: 4, grid_y: 4}
)";

class VertiportConfigErrorTest : public testing::Test {
 protected:
  /// Writes `text` to a fresh file in the test's temporary directory; returns its path.
  std::string Write(const std::string& text) {
    const std::string path = testing::TempDir() + "vertiport_structure_test_" +
                             testing::UnitTest::GetInstance()->current_test_info()->name() +
                             "_" + std::to_string(files_++) + ".yaml";
    std::ofstream(path) << text;
    return path;
  }
  /// `kValid` with `from` replaced by `to` (which must occur).
  std::string Broken(const std::string& from, const std::string& to) {
    std::string text = kValid;
    const std::size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return Write(text);
  }
  /// The ConfigError message of loading `path`; a test failure if none is thrown.
  static std::string LoadError(const std::string& path) {
    try {
      VertiportStructure::Load(path);
    } catch (const io::ConfigError& e) {
      return e.what();
    }
    ADD_FAILURE() << "no ConfigError for " << path;
    return "";
  }
  static void ExpectMessage(const std::string& path, const std::string& pattern) {
    const std::string message = LoadError(path);
    EXPECT_TRUE(std::regex_search(message, std::regex(pattern)))
        << "message: " << message << "\npattern: " << pattern;
    EXPECT_EQ(message.rfind(path, 0), 0u) << "message should start with the file: " << message;
  }
  int files_ = 0;
};

TEST_F(VertiportConfigErrorTest, ValidFileLoads) {
  const VertiportStructure vp = VertiportStructure::Load(Write(kValid));
  EXPECT_EQ(vp.components().size(), 2u);
  EXPECT_EQ(vp.pads().size(), 1u);
  EXPECT_EQ(vp.region_points().size(), 16u);
}

TEST_F(VertiportConfigErrorTest, UnknownKey) {
  ExpectMessage(Broken("radius: 0.2,", "radius: 0.2, colour: red,"),
                R"(components\[0\]\.colour: unknown field)");
  ExpectMessage(Broken("region_a:", "extra: 1\nregion_a:"), R"(: extra: unknown field)");
}

TEST_F(VertiportConfigErrorTest, NegativeRadius) {
  ExpectMessage(Broken("radius: 0.1", "radius: -0.1"),
                R"(components\[1\]\.radius: value '-0\.1' must be > 0)");
}

TEST_F(VertiportConfigErrorTest, ZeroLength) {
  ExpectMessage(Broken("length: 1.6", "length: 0"),
                R"(components\[1\]\.length: value '0' must be > 0)");
}

TEST_F(VertiportConfigErrorTest, ZeroLengthAxis) {
  ExpectMessage(Broken("center: [2, 0, 0.8], axis: [0, 0, 1]", "center: [2, 0, 0.8], axis: [0, 0, 0]"),
                R"(components\[1\]\.axis: zero-length axis)");
}

TEST_F(VertiportConfigErrorTest, NonFiniteNumbers) {
  ExpectMessage(Broken("radius: 0.1", "radius: .nan"),
                R"(components\[1\]\.radius: value '\.nan' must be > 0)");
  ExpectMessage(Broken("center: [2, 0, 0.8]", "center: [2, .nan, 0.8]"),
                R"(components\[1\]\.center: value .* must be finite)");
  ExpectMessage(Broken("size_x: 3.0", "size_x: .inf"),
                R"(region_a\.size_x: value '\.inf' must be >= 0)");
}

TEST_F(VertiportConfigErrorTest, MissingFile) {
  const std::string path = testing::TempDir() + "vertiport_structure_test_no_such_file.yaml";
  ExpectMessage(path, "cannot open file for reading");
}

TEST_F(VertiportConfigErrorTest, MalformedYaml) {
  ExpectMessage(Write("components: [ {name: a, kind: pad\nlanding_points: ]\n"),
                "malformed YAML at line [0-9]+");
}

TEST_F(VertiportConfigErrorTest, DuplicateName) {
  ExpectMessage(Broken("name: spine", "name: pad_a"),
                R"(components\[1\]\.name: duplicate component name 'pad_a')");
}

TEST_F(VertiportConfigErrorTest, LandingPointNamingAnUnknownPad) {
  ExpectMessage(Broken("pad: pad_a", "pad: pad_zz"),
                R"(landing_points\[0\]\.pad: value 'pad_zz' names no component)");
}

TEST_F(VertiportConfigErrorTest, LandingPointOnANonPadOrInsideTheStructure) {
  ExpectMessage(Broken("pad: pad_a", "pad: spine"),
                R"(landing_points\[0\]\.pad: value 'spine' is a spine, not a pad)");
  ExpectMessage(Broken("point: [0, 0, 0.9]", "point: [2, 0, 0.8]"),
                R"(landing_points\[0\]\.point: lies inside component 'spine')");
}

TEST_F(VertiportConfigErrorTest, BadKindMissingFieldAndGridRange) {
  ExpectMessage(Broken("kind: spine", "kind: tower"),
                R"(components\[1\]\.kind: value 'tower' must be one of pad, frame, spine, base)");
  ExpectMessage(Broken(", radius: 0.1", ""), R"(components\[1\]\.radius: is required but missing)");
  ExpectMessage(Broken("grid_x: 4", "grid_x: 0"),
                R"(region_a\.grid_x: value '0' must be in \[1, 1000\])");
}

TEST_F(VertiportConfigErrorTest, ShapeKeyDefaultsToCylinderAndRejectsUnknownShapes) {
  EXPECT_NO_THROW(VertiportStructure::Load(Broken("kind: spine,", "kind: spine, shape: cylinder,")));
  ExpectMessage(Broken("kind: spine,", "kind: spine, shape: torus,"),
                R"(components\[1\]\.shape: value 'torus' must be one of cylinder)");
}

}  // namespace
}  // namespace vp::geometry
