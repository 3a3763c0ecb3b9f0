// Eq. (2): the kinematic path P' = -grad V / |grad V| (unit speed, so t is arc length) from the start,
// integrated by SUNDIALS ARKODE (explicit Dormand-Prince 5(4)) until it enters the goal region.
#pragma once
#include <string>
#include <vector>

#include "hpfvva/planner/field.hpp"
#include "hpfvva/planner/geometry.hpp"

namespace hpfvva {

struct PathSettings {
  double rtol = 1e-7;
  double atol = 0.0;            // 0: 1e-6 grid cells
  double output_spacing = 0.0;  // arc length between stored points; 0: half a grid cell
  double max_length = 0.0;      // 0: derived from the number of reachable nodes
  long max_steps = 200000;      // integrator steps over the whole path
  PathSettings() = default;
};

// How the traced path ended; `unreachable`: not traced, the start is cut off from the goal.
enum class PathStatus { reached, stalled, collided, left_world, length_limit, failed, unreachable };
const char* to_string(PathStatus s);

struct KinematicPath {
  std::vector<double> s;  // arc length at each stored point
  std::vector<Vec3> points;
  PathStatus status = PathStatus::failed;
  std::string message;
  double length = 0.0;
  double min_clearance;           // to the obstacles as given (+inf without obstacles)
  double min_boundary_clearance;  // to the outer box
  long steps = 0, rhs_evals = 0;
};

// Distance from each point to the polyline through `path` (over the first dims coordinates): how far a dynamic
// trajectory strays from the kinematic path of eq. (2) (proposition 3). A one-point path: the distance to it.
std::vector<double> polyline_distances(const std::vector<Vec3>& points, const std::vector<Vec3>& path, int dims);

KinematicPath integrate_path(const HarmonicField& field, const ShapeList& obstacles, const Vec3& start,
                             const Vec3& goal, double goal_radius, const PathSettings& settings);

}  // namespace hpfvva
