// Reading OctoMap files (.bt) into a dense voxel map at the tree's finest resolution.
#pragma once
#include <cstdint>
#include <string>
#include <vector>

#include "hpfvva/planner/grid.hpp"

namespace hpfvva {

// state[(layer * rows + row) * cols + col]: row 0 at y = upper[1], layer 0 at z = lower[2] (the layout of
// ImageShape); each voxel is one cell of the tree's finest resolution.
struct VoxelMap {
  static constexpr std::uint8_t kFree = 0, kOccupied = 1, kUnknown = 2;
  double resolution = 0.0;
  Vec3 lower{0.0, 0.0, 0.0}, upper{0.0, 0.0, 0.0};  // the bounding box of the tree's known leaves
  std::int64_t layers = 0, rows = 0, cols = 0;
  std::vector<std::uint8_t> state;
  std::int64_t occupied_leaves = 0, free_leaves = 0;
};

// An OctoMap binary file (.bt): occupied leaves (the tree's occupancy threshold) kOccupied, free leaves kFree,
// the rest of the bounding box kUnknown. Throws std::runtime_error naming the function and the file on any
// failure, and std::length_error when the box holds more than max_voxels voxels.
VoxelMap read_octomap(const std::string& path, std::int64_t max_voxels);

}  // namespace hpfvva
