// The boundary-value problems' linear systems solved by structured-grid multigrid: HYPRE's PFMG as the
// preconditioner of conjugate gradients on HYPRE's Struct interface. The operator is the direct path's
// (LaplacianSystem: the same conductances 2 s_i s_j / (s_i + s_j), the same halved boundary edges of an open
// boundary), with every Dirichlet node an identity row, so both solve the same discrete problem.
//
// Distributed: launched by mpiexec with N > 1 ranks, the grid is split into N slabs along its first axis
// (HYPRE's struct boxes, one per rank); each rank assembles the stencil of its own slab only, the solve is
// collective over MPI_COMM_WORLD, and every rank receives the whole solution (an all-gather), so that the
// rest of the plan runs identically everywhere. One process: MPI_COMM_SELF, MPI initialised on first use.
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hpfvva/planner/harmonic.hpp"

namespace hpfvva {

struct MultigridReport {
  int iterations = 0;
  double relative_residual = 0.0;  // ||b - A x|| / ||b|| at the end
  bool converged = false;
};

// MPI_Init_thread (serialized) unless MPI is running already; MPI_Finalize at exit when it was started here.
void ensure_mpi();
// This process's rank and the number of ranks of MPI_COMM_WORLD (starts MPI).
struct MpiWorld {
  int rank = 0, size = 1;
};
MpiWorld mpi_world();
// A collective check before a collective solve (every rank of MPI_COMM_WORLD calls it): the lowest rank that
// refused (its own checks failed, `refused`) and that rank's message, or {-1, ""} when none did. A rank that
// refuses alone would otherwise leave the others waiting in the solve for good.
struct MpiRefusal {
  int rank = -1;
  std::string message;
};
MpiRefusal mpi_first_refusal(bool refused, const std::string& message);

// A grid split into slabs of its first axis over the ranks of a world, as MultigridSolver splits it: slabs of
// at least two planes each, ranks beyond what the planes allow holding none. Rank r owns the first-axis indices
// [lo[r], hi[r]). `size` 1 (one process, or a grid of fewer than four planes): the whole grid, no collective.
struct Slabs {
  int rank = 0, size = 1;
  std::vector<std::int64_t> lo, hi;
  static Slabs of(std::int64_t planes, const MpiWorld& world);
  // The split a collective plan of this grid uses: MPI_COMM_WORLD's when MPI runs with several ranks, else one.
  // Never starts MPI.
  static Slabs running(std::int64_t planes);
  bool distributed() const { return size > 1; }
};
// Each rank filled its own slab's part of v (plane: nodes per first-axis index); afterwards every rank holds all
// of it (MPI_Allgatherv over MPI_COMM_WORLD; nothing when not distributed).
void gather_slabs(std::vector<std::uint8_t>& v, const Slabs& slabs, std::int64_t plane);
void gather_slabs(std::vector<double>& v, const Slabs& slabs, std::int64_t plane);

// One HYPRE Struct system on the grid, kept across solves: the grid, stencil, matrix, vectors and solver
// objects are created once; set_operator() replaces the matrix values (new Dirichlet nodes, new
// conductivities) and redoes the multigrid set-up, solve() may be called for many right-hand sides and warm
// starts. Every call is collective when distributed. Throws std::runtime_error naming the HYPRE function.
class MultigridSolver {
 public:
  MultigridSolver(const Grid& grid, double tolerance, int max_iterations);
  ~MultigridSolver();
  MultigridSolver(const MultigridSolver&) = delete;
  MultigridSolver& operator=(const MultigridSolver&) = delete;

  // div(sigma grad) on the nodes with dirichlet[i] == 0 (sigma: per node, empty for 1), identity rows on the
  // others; `open`: zero flux across the outer boundary.
  void set_operator(const std::vector<std::uint8_t>& dirichlet, bool open, const std::vector<double>& conductivity);
  // Rows of the nodes within the index box [lower, upper] (per grid axis, inclusive) set again from `dirichlet`
  // (the boundary and conductivity of the last set_operator), keeping that call's multigrid set-up: CG then runs
  // on the new operator, preconditioned by the hierarchy of a nearby one (exact still, only its iterations may
  // grow). The replanner's moving spheres change a few rows: this costs those rows, not a set-up.
  // `setup`: build the hierarchy again for the new operator (fewer CG iterations, at the cost of a set-up).
  void update_rows(const std::vector<std::uint8_t>& dirichlet, const Index3& lower, const Index3& upper,
                   bool setup = false);
  // The solution (by node, the whole grid) with the Dirichlet nodes at `values`; `initial` (by node, may be
  // empty): the starting iterate. Throws std::runtime_error when CG does not reach the tolerance within the
  // iteration limit.
  std::vector<double> solve(const std::vector<double>& values, MultigridReport& report,
                            const std::vector<double>& initial = {});
  // y with (A y)_i = source[i] at the free nodes and y = 0 at the Dirichlet nodes (by node, the whole grid), by
  // CG from zero on the same hierarchy, to the relative residual `tolerance` or until the iteration limit:
  // it never throws for a CG that stopped short (report.converged says so); its callers check what it returns.
  std::vector<double> solve_source(const std::vector<double>& source, double tolerance, MultigridReport& report);
  // The operator in its row-sum form at every free node i, out[i] = sum_j w_ij (v_i - v_j) over the stencil's
  // neighbours j (Dirichlet ones included, at their entries of v): b - A x is -out for v = x with the Dirichlet
  // nodes at their values. magnitude[i] = sum_j w_ij (|v_i| + |v_j|), so that the rounding of out[i] is at most
  // 16 eps magnitude[i]. Both 0 at Dirichlet nodes. Computed on every rank over the whole grid (no collective).
  void apply(const std::vector<double>& v, std::vector<double>& out, std::vector<double>& magnitude) const;
  // apply() split over the ranks: each computes its own slab's rows and all-gathers them (collective when
  // distributed). The same numbers as apply(), row by row.
  void apply_split(const std::vector<double>& v, std::vector<double>& out, std::vector<double>& magnitude) const;
  // The slabs the solver's grid is split into (one, in one process).
  const Slabs& slabs() const;
  const Grid& grid() const;
  // One free node's row of apply(): returns out[i]; magnitude and diagonal (sum_j w_ij) through the references.
  double apply_row(const std::vector<double>& v, std::int64_t i, double& magnitude, double& diagonal) const;
  // The stencil's neighbours of node i: up to 2 dims node indices written to `out`, their count returned.
  int neighbours(std::int64_t i, std::int64_t out[6]) const;
  const std::vector<std::uint8_t>& dirichlet() const;
  int ranks() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One solve of an assembled LaplacianSystem (its Dirichlet nodes, conductivities and boundary) by multigrid.
std::vector<double> solve_multigrid(const LaplacianSystem& system, const std::vector<double>& dirichlet_values,
                                    double tolerance, int max_iterations, MultigridReport& report,
                                    const std::vector<double>& initial = {});

}  // namespace hpfvva
