#pragma once
/// OctoMap occupancy of the static structure for planners: a conservative pre-check.
/// OctoMap headers stay inside occupancy.cc.
///
/// Guarantee: every voxel that intersects the structure inflated by `inflate` is occupied
/// (!IsOccupied(p) implies the point p is farther than `inflate` from every component).
/// Occupied voxels all lie within one voxel diagonal of the inflated structure.
///
/// The tree knows (occupied or free) every voxel of the inflated structure's bounding box;
/// space outside that box is left unknown and is free, since it lies outside every inflated
/// component's bounding box. IsOccupied reads all of it through one dense bitmap, O(1).

#include "geometry/vertiport_structure.h"

#include <memory>
#include <string>

namespace vp::geometry {

struct OccupancyOptions {
  double resolution = 0.05;  ///< voxel edge, m, > 0
  double inflate = 0.2;      ///< margin added to every component, m, >= 0
};

class StructureOccupancy {
 public:
  StructureOccupancy(const VertiportStructure& structure, const OccupancyOptions& options);
  ~StructureOccupancy();
  StructureOccupancy(StructureOccupancy&&) noexcept;
  StructureOccupancy& operator=(StructureOccupancy&&) noexcept;

  const OccupancyOptions& options() const;
  /// True if the voxel containing p (m, world frame) is occupied, i.e. conservatively near the
  /// inflated structure. O(1), thread-safe. A point with a NaN coordinate reads as occupied.
  bool IsOccupied(const Vec3& p) const;
  /// Number of occupied leaf voxels at full resolution.
  std::size_t NumOccupiedVoxels() const;
  /// Centres of all occupied leaf voxels at full resolution (tests, visualisation).
  std::vector<Vec3> OccupiedVoxelCenters() const;
  /// Bytes held by the pruned OcTree (octomap::OcTree::memoryUsage), not the lookup grid.
  std::size_t MemoryUsageBytes() const;
  /// Writes the tree as an OctoMap binary file (.bt) that octovis opens; atomic.
  void WriteBinary(const std::string& path) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace vp::geometry
