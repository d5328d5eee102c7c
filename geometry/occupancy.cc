#include "geometry/occupancy.h"

#include "base/atomic_file.h"
#include "base/config_reader.h"

#include <octomap/OcTree.h>

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

namespace vp::geometry {
namespace {

/// Slack on the voxel test and the box, m: absorbs rounding so that a point exactly on the
/// inflated surface or a voxel face can never land in a voxel that was left free.
constexpr double kTolerance = 1e-9;

/// Voxels the known box may hold. Every one is inserted before pruning: 1.5e7 (0.01 m) took
/// 12 s and 0.8 GB here, so beyond this a resolution is a mistake, not a request to honour.
constexpr double kMaxVoxels = 3.2e7;

/// OctoMap keys are 16-bit with the origin at 2^15 (OcTreeBaseImpl::tree_max_val).
constexpr int kKeyOrigin = 32768;

void CheckOption(double value, bool ok, const char* name, const char* rule) {
  if (!ok) {
    std::ostringstream out;
    out << "occupancy option " << name << ": value " << value << " must be " << rule;
    throw io::ConfigError(out.str());
  }
}

/// The shortest decimal that reads back as exactly `value` ("0.05", not "0.050000000000000003").
std::string ShortestRoundTrip(double value) {
  char buf[32];
  const std::to_chars_result r = std::to_chars(buf, buf + sizeof(buf), value);
  return std::string(buf, r.ptr);
}

/// Calls f(key) for every occupied voxel at full resolution, expanding pruned leaves.
template <typename F>
void ForEachOccupiedVoxel(const octomap::OcTree& tree, F&& f) {
  const unsigned max_depth = tree.getTreeDepth();
  for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    // A leaf at depth d spans n = 2^(max_depth - d) keys per axis; its key is the block's
    // centre key, first + n/2 (n/2 == 0 for a full-resolution leaf).
    const int n = 1 << (max_depth - it.getDepth());
    const octomap::OcTreeKey& centre = it.getKey();
    const int x0 = centre[0] - n / 2, y0 = centre[1] - n / 2, z0 = centre[2] - n / 2;
    for (int z = z0; z < z0 + n; ++z) {
      for (int y = y0; y < y0 + n; ++y) {
        for (int x = x0; x < x0 + n; ++x) {
          f(octomap::OcTreeKey(static_cast<octomap::key_type>(x), static_cast<octomap::key_type>(y),
                               static_cast<octomap::key_type>(z)));
        }
      }
    }
  }
}

}  // namespace

struct StructureOccupancy::Impl {
  explicit Impl(const OccupancyOptions& o) : options(o), tree(o.resolution) {}

  OccupancyOptions options;
  octomap::OcTree tree;
  std::size_t num_occupied = 0;

  // Dense bitmap over the known box, filled from the pruned tree, for O(1) lookups. Voxel
  // index along an axis is floor(coordinate * (1 / resolution)) - first_index, the formula of
  // OcTree::coordToKey(double), so the bitmap and the tree never disagree.
  double inv_resolution = 0.0;
  std::array<double, 3> first_index{};
  std::array<double, 3> size{};  // voxels per axis, as doubles for the range test
  std::size_t nx = 0, ny = 0;
  std::vector<std::uint64_t> bits;

  std::size_t Index(const octomap::OcTreeKey& key) const {
    const auto axis = [&](int i) {
      return static_cast<std::size_t>(int(key[i]) - kKeyOrigin - int(first_index[i]));
    };
    return (axis(2) * ny + axis(1)) * nx + axis(0);
  }
};

StructureOccupancy::StructureOccupancy(const VertiportStructure& structure,
                                       const OccupancyOptions& options) {
  const double res = options.resolution;
  const double inflate = options.inflate;
  CheckOption(res, std::isfinite(res) && res > 0.0, "resolution", "finite and > 0 (m)");
  CheckOption(inflate, std::isfinite(inflate) && inflate >= 0.0, "inflate",
              "finite and >= 0 (m)");
  impl_ = std::make_unique<Impl>(options);
  Impl& m = *impl_;
  octomap::OcTree& tree = m.tree;
  m.inv_resolution = 1.0 / res;

  // The known box: union of the components' bounding boxes, each inflated. Every voxel that
  // can meet an inflated component has an index in it.
  if (!structure.components().empty()) {
    Vec3 lo, hi;
    structure.Bounds(&lo, &hi);
    const double pad = inflate + kTolerance;
    double count = 1.0;
    for (int i = 0; i < 3; ++i) {
      m.first_index[i] = std::floor((lo[i] - pad) * m.inv_resolution);
      const double last_index = std::floor((hi[i] + pad) * m.inv_resolution);
      m.size[i] = last_index - m.first_index[i] + 1.0;
      count *= m.size[i];
      if (!(m.first_index[i] >= -kKeyOrigin && last_index < kKeyOrigin)) {
        std::ostringstream out;
        out << "occupancy options resolution " << res << " and inflate " << inflate
            << ": the inflated structure (" << lo[i] - pad << " .. " << hi[i] + pad
            << " m along axis " << i << ") exceeds the OcTree's +/-" << kKeyOrigin * res
            << " m";
        throw io::ConfigError(out.str());
      }
    }
    if (count > kMaxVoxels) {
      std::ostringstream out;
      out << "occupancy options resolution " << res << " and inflate " << inflate << " need "
          << count << " voxels around the structure (limit " << kMaxVoxels
          << "); use a coarser resolution";
      throw io::ConfigError(out.str());
    }
  }
  m.nx = static_cast<std::size_t>(m.size[0]);
  m.ny = static_cast<std::size_t>(m.size[1]);
  const std::size_t total = m.nx * m.ny * static_cast<std::size_t>(m.size[2]);

  // A voxel (cube of edge res) meets the inflated structure only if its centre is within
  // inflate + half its diagonal of the structure; marking exactly those is conservative and
  // keeps every occupied centre within half a diagonal of the inflated structure. Leaves get
  // the clamping extremes, so the tree is already maximum-likelihood and octovis shows it.
  const double threshold = inflate + 0.5 * std::sqrt(3.0) * res + kTolerance;
  const float occupied_log_odds = tree.getClampingThresMaxLog();
  const float free_log_odds = tree.getClampingThresMinLog();
  for (std::size_t z = 0; z < static_cast<std::size_t>(m.size[2]); ++z) {
    for (std::size_t y = 0; y < m.ny; ++y) {
      for (std::size_t x = 0; x < m.nx; ++x) {
        const std::array<std::size_t, 3> ijk = {x, y, z};
        octomap::OcTreeKey key;
        Vec3 centre;
        for (int i = 0; i < 3; ++i) {
          key[i] = static_cast<octomap::key_type>(int(m.first_index[i]) + int(ijk[i]) + kKeyOrigin);
          centre[i] = tree.keyToCoord(key[i]);
        }
        const bool hit = structure.PointDistance(centre).signed_distance <= threshold;
        tree.setNodeValue(key, hit ? occupied_log_odds : free_log_odds, /*lazy_eval=*/true);
      }
    }
  }
  tree.updateInnerOccupancy();
  tree.prune();

  m.bits.assign((total + 63) / 64, 0);
  ForEachOccupiedVoxel(tree, [&](const octomap::OcTreeKey& key) {
    const std::size_t i = m.Index(key);
    m.bits[i >> 6] |= std::uint64_t{1} << (i & 63);
    ++m.num_occupied;
  });
}

StructureOccupancy::~StructureOccupancy() = default;
StructureOccupancy::StructureOccupancy(StructureOccupancy&&) noexcept = default;
StructureOccupancy& StructureOccupancy::operator=(StructureOccupancy&&) noexcept = default;

const OccupancyOptions& StructureOccupancy::options() const { return impl_->options; }

bool StructureOccupancy::IsOccupied(const Vec3& p) const {
  const Impl& m = *impl_;
  const double fx = std::floor(p.x() * m.inv_resolution) - m.first_index[0];
  const double fy = std::floor(p.y() * m.inv_resolution) - m.first_index[1];
  const double fz = std::floor(p.z() * m.inv_resolution) - m.first_index[2];
  // Bitwise & rather than &&: one well-predicted branch instead of six random ones (26 ns ->
  // 8 ns per lookup over the airspace, measured here).
  const bool inside = (fx >= 0.0) & (fx < m.size[0]) & (fy >= 0.0) & (fy < m.size[1]) &
                      (fz >= 0.0) & (fz < m.size[2]);
  if (!inside) {
    // Outside the known box is free; a NaN point is not known to be anywhere: occupied.
    return p.hasNaN();
  }
  const std::size_t i =
      (static_cast<std::size_t>(fz) * m.ny + static_cast<std::size_t>(fy)) * m.nx +
      static_cast<std::size_t>(fx);
  return (m.bits[i >> 6] >> (i & 63)) & 1u;
}

std::size_t StructureOccupancy::NumOccupiedVoxels() const { return impl_->num_occupied; }

std::vector<Vec3> StructureOccupancy::OccupiedVoxelCenters() const {
  const octomap::OcTree& tree = impl_->tree;
  std::vector<Vec3> centres;
  centres.reserve(impl_->num_occupied);
  ForEachOccupiedVoxel(tree, [&](const octomap::OcTreeKey& key) {
    centres.emplace_back(tree.keyToCoord(key[0]), tree.keyToCoord(key[1]),
                         tree.keyToCoord(key[2]));
  });
  return centres;
}

std::size_t StructureOccupancy::MemoryUsageBytes() const { return impl_->tree.memoryUsage(); }

void StructureOccupancy::WriteBinary(const std::string& path) const {
  const octomap::OcTree& tree = impl_->tree;
  io::AtomicFile file(path, std::ios::binary);
  std::ostream& out = file.stream();
  // The header AbstractOccupancyOcTree::writeBinaryConst writes, but written here: that one
  // prints the resolution with 6 significant digits (1/30 m would read back as 0.0333333 m and
  // shift the voxel grid), and Debian's liboctomap, built without NDEBUG, then prints " done."
  // on stderr. The tree is already pruned and maximum-likelihood, as the format expects.
  out << "# Octomap OcTree binary file\n"
      << "# the vertiport's static structure, inflated (vertiport export-octomap)\n#\n"
      << "id " << tree.getTreeType() << "\n"
      << "size " << tree.size() << "\n"
      << "res " << ShortestRoundTrip(tree.getResolution()) << "\n"
      << "data\n";
  tree.writeBinaryData(out);
  if (!out) throw std::runtime_error(path + ": writing the OctoMap tree failed");
  file.Commit();
}

}  // namespace vp::geometry
