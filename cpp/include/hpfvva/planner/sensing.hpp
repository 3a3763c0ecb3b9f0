// Flying on what the vehicle has seen (contract v2, "Unknown environments, local sensing"; the paper's section
// II variant [36]): a range sensor with line of sight on the planner's grid, filling the vehicle's own map of
// the nodes, which the Replanner then plans on.
#pragma once
#include <cstdint>
#include <vector>

#include "hpfvva/planner/grid.hpp"

namespace hpfvva {

// A node of the known map: not seen yet, seen free, seen occupied.
enum KnownState : std::uint8_t { kUnseen = 0, kSeenFree = 1, kSeenOccupied = 2 };

struct SensorSettings {
  double range = 2.0;  // the sensor sees nodes within this distance
  double fov = 360.0;  // degrees, centred on the heading (360: all around)
  SensorSettings() = default;
};

class KnownMap {
 public:
  // truth: 1 where a node is an obstacle of the world (the planner's marking, margin included), one per node.
  // Throws std::invalid_argument on a size mismatch.
  KnownMap(Grid grid, std::vector<std::uint8_t> truth);

  // A look from p along `heading` (any length; zero: all around) at time t: every node within range and the
  // field of view whose segment from p meets no obstacle node before it (line of sight, sampled at a quarter
  // of the spacing) becomes known, free or occupied. Returns how many nodes became known; `changed_occupied`
  // and `changed_free` (may be null) count the new occupied and free ones.
  std::int64_t sense(const Vec3& p, const Vec3& heading, const SensorSettings& s, double t,
                     std::int64_t* changed_occupied = nullptr, std::int64_t* changed_free = nullptr);

  const Grid& grid() const { return grid_; }
  const std::vector<std::uint8_t>& state() const { return state_; }
  const std::vector<std::uint8_t>& truth() const { return truth_; }
  // The time each node became known (-1: never).
  const std::vector<double>& seen_time() const { return seen_; }
  std::int64_t known() const { return known_; }
  double known_fraction() const { return static_cast<double>(known_) / static_cast<double>(grid_.size()); }
  // The planner's extra obstacle nodes: seen occupied, and unseen ones when unknown is an obstacle.
  std::vector<std::uint8_t> blocked(bool unknown_is_obstacle) const;

 private:
  Grid grid_;
  std::vector<std::uint8_t> truth_, state_;
  std::vector<double> seen_;
  std::int64_t known_ = 0;
  std::int64_t nearest(const Vec3& p) const;
};

}  // namespace hpfvva
