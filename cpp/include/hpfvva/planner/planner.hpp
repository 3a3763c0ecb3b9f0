// The planners of section II on one node grid. plan() runs five stages: node classification (the boundary
// data), conductivity, solve, post-processing, kinematic path (eq. 2). The boundary-value problem itself is
// one of three problem types (problem.hpp): eq. (1) harmonic, eq. (3) directional, eq. (4) weighted. Every
// solve is for W = 1 - V in extended-exponent arithmetic, so that every free node connected to the goal keeps
// a resolvable descent direction at any maze depth.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hpfvva/planner/field.hpp"
#include "hpfvva/planner/geometry.hpp"
#include "hpfvva/planner/harmonic.hpp"
#include "hpfvva/planner/path.hpp"

namespace hpfvva {

// Eq. (1), (3) or (4); chosen from the settings (regions: eq. (3); a fitness map: eq. (4)).
enum class ProblemType { harmonic, directional, weighted, drift };
// "scaled": W = 1 - V, extended range; "direct": eq. (1) as printed, V in double precision.
enum class Formulation { scaled, direct };
enum class PlanStatus { reached, not_reached };
// The linear solver of the boundary-value problem: `automatic` picks multigrid for 3-D problems of more
// than kMultigridUnknowns3d unknowns (2-D: kMultigridUnknowns2d), and for every field replanned on what a
// sensor sees (warm-started multigrid replans are 5 to 10 times cheaper than refactorizations there, since
// each look changes many rows: bench/sensing.py, docs/sensing.md), the direct sparse Cholesky otherwise. The
// eq. (1) formulation as printed (Formulation::direct, V in double precision) always solves directly.
enum class SolverMethod { automatic, direct, multigrid };
constexpr std::int64_t kMultigridUnknowns3d = 150000, kMultigridUnknowns2d = 250000;
// Whether plan() solves a problem of this many unknowns by multigrid (the one place that decides it).
bool chooses_multigrid(SolverMethod method, Formulation formulation, int dims, std::int64_t unknowns,
                       bool sensed = false);
// The fixed-point iteration of eq. (3): `none` without directional regions.
enum class DirectionalStatus { none, settled, cycle, not_settled };
const char* to_string(ProblemType t);
const char* to_string(Formulation f);
const char* to_string(PlanStatus s);
const char* to_string(DirectionalStatus s);
const char* to_string(SolverMethod m);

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
  double goal_radius = 0.0;  // 0: two grid cells
  Formulation formulation = Formulation::scaled;
  SolverMethod method = SolverMethod::automatic;
  bool sensed = false;  // the field is replanned on what a sensor sees (chooses_multigrid)
  double tolerance = 1e-10;  // multigrid: relative residual of the CG iteration
  int max_iterations = 500;  // multigrid: CG iterations per solve
  // multigrid: the deep remainder from the certificate of docs/planner.md ("Certified depth"), its relative
  // accuracy and its CG solve's tolerance; certify = false: every free node below 10^3 x tolerance instead
  bool certify = true;
  bool certify_always = false;  // also where the floor's remainder is small enough for the direct solve
  double certified_accuracy = 1e-3;
  double certificate_tolerance = 1e-2;  // a failed certificate is tried once more at 1e-6
  double margin = -1.0;      // obstacle inflation for node marking; < 0: half a cell diagonal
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
  // The drift planner (contract v2, [field] type = "drift"; docs/planner.md): eq. (1)'s boundary data with a
  // conductivity per node and axis, sigma_k = exp(drift_gain w_k d_k / drift_speed), d = -grad V / |grad V|,
  // so that conduction is easier where the motion goes with the wind; a fixed-point iteration on sigma like
  // eq. (3)'s. drift_wind: the known wind at every node, 3 per node (node-major). drift_gain = 0: eq. (1)'s field.
  bool drift = false;
  std::vector<double> drift_wind;
  double drift_gain = 2.0;  // 2: the corridor attenuation scales as the travel time, to first order in |w|
  double drift_speed = 1.0;
  int max_drift_iterations = 40;
  double drift_tolerance = 1e-3;  // settled when no ln sigma would change by more
  PlannerSettings() = default;
};

struct NodeCounts {
  std::int64_t cells = 0, free_cells = 0, reachable_cells = 0, goal_cells = 0, unknowns = 0, flat_cells = 0;
};
struct SolverReport {
  SolverMethod method = SolverMethod::direct;  // the one used
  int iterations = 0;                          // multigrid: CG iterations over every solve (0: direct)
  double relative_residual = 0.0;              // multigrid: of the first solve
  int ranks = 1;                               // MPI ranks the multigrid solve was split over
  int classification_ranks = 1;                // MPI ranks the node classification was split over
  int levels = 0;                              // solves of the final field: 1 + the deep-maze levels re-solved
  std::int64_t deep_unknowns = 0;              // unknowns of those extra solves
  int deep_multigrid_levels = 0;               // of those solves, the ones by multigrid (on their bounding box)
  // multigrid: whether the first solve's resolution was certified (docs/planner.md, "Certified depth"; 0: the
  // floor safety x tolerance decided), and the CG iterations of the certificates' solves (part of iterations)
  bool certified = false;
  int certificate_iterations = 0;
  double factor_nonzeros = 0.0;
  std::string ordering;
};
struct DirectionalReport {
  DirectionalStatus status = DirectionalStatus::none;
  int iterations = 0;
  std::int64_t nodes = 0, changed = 0, backward = 0;
  int period = 0;
  double change = 0.0;  // max relative change of W in the last iteration
  // Where the pattern still moved in the last iteration (not settled, or a cycle): the box of the nodes whose
  // forward/backward flag changed (lower = upper = 0 when none did).
  Vec3 changed_lower{0.0, 0.0, 0.0}, changed_upper{0.0, 0.0, 0.0};
};
struct DriftReport {
  DirectionalStatus status = DirectionalStatus::none;
  int iterations = 0;
  double change = 0.0;                      // max |ln sigma| change the last iteration asked for
  double sigma_min = 1.0, sigma_max = 1.0;  // over the conductivities solved with
};
struct PlanTimings {
  double assemble = 0.0, factor = 0.0, triangular = 0.0, solve = 0.0, path = 0.0;
};

struct PlanResult {
  std::shared_ptr<const HarmonicField> field;
  KinematicPath path;
  PlanStatus status = PlanStatus::not_reached;
  std::string message;
  ProblemType problem = ProblemType::harmonic;
  bool start_connected = false;
  double margin = 0.0, goal_radius = 0.0;
  double start_radius = 0.0;  // eq. (4)'s start region as used (0 for the other problems)
  NodeCounts nodes;
  SolverReport solver;
  DirectionalReport directional;
  DriftReport drift;
  PlanTimings timings;
};

double default_margin(const Grid& grid);
// Throws SettingError (errors.hpp) naming the setting at fault.
PlanResult plan(const PlannerSettings& settings);
// The kinematic path of eq. (2) on a solved plan's field from another start (settings.start ignored): not traced
// (status unreachable, at once) when no node of the start's grid cell is connected to the goal.
KinematicPath path_from(const PlannerSettings& settings, const PlanResult& plan, const Vec3& start);

}  // namespace hpfvva
