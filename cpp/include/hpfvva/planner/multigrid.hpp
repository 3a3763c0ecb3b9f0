// The boundary-value problems' linear systems solved by structured-grid multigrid: HYPRE's PFMG as the
// preconditioner of conjugate gradients on HYPRE's Struct interface. The system is the direct path's
// (LaplacianSystem: the same conductances, the same Dirichlet elimination), so both solve the same discrete
// problem; Dirichlet nodes are identity rows. One process (MPI_COMM_SELF); MPI is initialised on first use.
#pragma once
#include <vector>

#include "hpfvva/planner/harmonic.hpp"

namespace hpfvva {

struct MultigridReport {
  int iterations = 0;
  double relative_residual = 0.0;  // ||b - A x|| / ||b|| at the end
  bool converged = false;
};

// Full-grid solution of the LaplacianSystem with the given Dirichlet values (by node), to a relative
// residual of `tolerance` (at most max_iterations CG iterations). `initial` (by node, may be empty): the
// starting iterate (a warm start). Throws std::runtime_error naming the HYPRE function on an error code.
std::vector<double> solve_multigrid(const LaplacianSystem& system, const std::vector<double>& dirichlet_values,
                                    double tolerance, int max_iterations, MultigridReport& report,
                                    const std::vector<double>& initial = {});

// MPI_Init_thread (serialized) unless MPI is running already; MPI_Finalize at exit when it was started here.
void ensure_mpi();

}  // namespace hpfvva
