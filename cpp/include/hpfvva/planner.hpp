// The harmonic potential planner of eq. (1)-(2): obstacles and outer boundary at V = 1, the goal region
// at V = 0, Laplace's equation between. Solved for W = 1 - V in extended-exponent arithmetic so that
// every free node connected to the goal keeps a resolvable descent direction at any maze depth.
#pragma once
#include <memory>
#include <string>

#include "hpfvva/field.hpp"
#include "hpfvva/geometry.hpp"
#include "hpfvva/harmonic.hpp"
#include "hpfvva/path.hpp"

namespace hpfvva {

// Eq. (3): a region Omega' where motion along `direction` (Lambda) is preferred.
struct DirectionalRegion {
  std::shared_ptr<const Shape> shape;
  Vec3 direction{1.0, 0.0, 0.0};
};

struct PlannerSettings {
  Grid grid;
  bool open_boundary = false;
  ShapeList obstacles;
  Vec3 start{0.0, 0.0, 0.0};
  Vec3 goal{0.0, 0.0, 0.0};
  double goal_radius = 0.0;            // 0: two grid cells
  std::string formulation = "scaled";  // "scaled" (W = 1 - V, extended range) or "direct" (eq. (1) as printed)
  double margin = -1.0;                // obstacle inflation for node marking; < 0: half a cell diagonal
  double flat_tolerance = 1e-12;
  bool compute_path = true;
  PathSettings path;
  // Directional constraints (eq. 3): conductivity sigma_forward where -grad V . Lambda > 0, else sigma_backward.
  std::vector<DirectionalRegion> regions;
  double sigma_forward = 1.0;
  double sigma_backward = 0.01;
  int max_directional_iterations = 50;
  // The weighted ("G-harmonic") planner of eq. (4): div(beta grad V) = 0, V = 1 on the start region, V = 0 on
  // the goal, zero flux on the outer boundary. One fitness beta in [0, 1] per node (empty: eq. (1)); beta = 0
  // nodes drop out of the problem. `forbidden`: the beta = 0 regions as given, never entered by the path.
  std::vector<double> fitness;
  double start_radius = 0.0;  // 0: two grid cells
  ShapeList forbidden;
  PlannerSettings() = default;
};

struct PlanResult {
  std::shared_ptr<const HarmonicField> field;
  KinematicPath path;
  std::string status;  // reached | not_reached
  std::string message;
  bool start_connected = false;
  std::int64_t cells = 0, free_cells = 0, reachable_cells = 0, goal_cells = 0, unknowns = 0, flat_cells = 0;
  double margin = 0.0, goal_radius = 0.0;
  int levels = 0;                  // solves: 1 + the deep-maze levels re-solved
  std::int64_t deep_unknowns = 0;  // unknowns of those extra solves
  double factor_nonzeros = 0.0;
  // Directional iteration (eq. 3): settled | cycle | not_settled ("" without regions).
  std::string directional_status;
  int directional_iterations = 0;
  std::int64_t directional_nodes = 0, directional_changed = 0, directional_backward = 0;
  int directional_period = 0;
  double directional_change = 0.0;  // max relative change of W in the last iteration
  std::string ordering;
  double assemble_seconds = 0.0, factor_seconds = 0.0, triangular_seconds = 0.0, solve_seconds = 0.0,
         path_seconds = 0.0;
};

double default_margin(const Grid& grid);
PlanResult plan(const PlannerSettings& settings);

// Replanning around moving spheres (other vehicles) on a fixed world, re-using the factorization's symbolic
// analysis: the unknowns are every free node connected to the goal; a node inside a moving sphere (grown by
// the margin) becomes Dirichlet W = 0 by turning its row and column of the matrix into the identity, which
// changes values only, so each replan is one numeric refactorization and two triangular solves.
class Replanner {
 public:
  explicit Replanner(const PlannerSettings& settings);  // harmonic (eq. 1) settings: grid, obstacles, goal
  std::shared_ptr<const HarmonicField> replan(const std::vector<Vec3>& centers, const std::vector<double>& radii);
  int replans() const { return replans_; }
  int analyses() const { return solver_->factor().analyze_count(); }
  std::int64_t last_flat_cells() const { return last_flat_; }
  double seconds() const { return seconds_; }

 private:
  PlannerSettings st_;
  std::vector<std::uint8_t> kind_;
  std::unique_ptr<HarmonicSolver> solver_;
  std::vector<double> base_rhs_;
  int replans_ = 0;
  std::int64_t last_flat_ = 0;
  double seconds_ = 0.0;
  double margin_ = 0.0;
};

}  // namespace hpfvva
