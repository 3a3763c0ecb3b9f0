#include "hpfvva/planner/multigrid.hpp"

#include <HYPRE_struct_ls.h>
#include <mpi.h>

#include <csignal>
#include <cmath>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>

namespace hpfvva {
namespace {
void check(HYPRE_Int code, const char* function) {
  if (code != 0) {
    char text[256] = {0};
    HYPRE_DescribeError(code, text);
    HYPRE_ClearAllErrors();
    throw std::runtime_error(std::string(function) + ": HYPRE error " + std::to_string(code) + " (" + text + ")");
  }
}

// RAII owners of the HYPRE Struct objects.
struct Grid3 {
  HYPRE_StructGrid h = nullptr;
  ~Grid3() {
    if (h) HYPRE_StructGridDestroy(h);
  }
};
struct Stencil {
  HYPRE_StructStencil h = nullptr;
  ~Stencil() {
    if (h) HYPRE_StructStencilDestroy(h);
  }
};
struct Matrix {
  HYPRE_StructMatrix h = nullptr;
  ~Matrix() {
    if (h) HYPRE_StructMatrixDestroy(h);
  }
};
struct Vector {
  HYPRE_StructVector h = nullptr;
  ~Vector() {
    if (h) HYPRE_StructVectorDestroy(h);
  }
};
struct Pcg {
  HYPRE_StructSolver h = nullptr;
  ~Pcg() {
    if (h) HYPRE_StructPCGDestroy(h);
  }
};
struct Pfmg {
  HYPRE_StructSolver h = nullptr;
  ~Pfmg() {
    if (h) HYPRE_StructPFMGDestroy(h);
  }
};
}  // namespace

void ensure_mpi() {
  static std::once_flag once;
  std::call_once(once, [] {
    int running = 0;
    MPI_Initialized(&running);
    if (running) return;
    int provided = 0;
    // OpenMPI installs its own signal handlers at MPI_Init: keep the process's (Python's SIGINT handler, so that
    // Ctrl-C during a solve still reaches the CLI and ends it with its one line).
    struct sigaction saved[3];
    const int kept[3] = {SIGINT, SIGTERM, SIGHUP};
    for (int q = 0; q < 3; ++q) sigaction(kept[q], nullptr, &saved[q]);
    const int rc = MPI_Init_thread(nullptr, nullptr, MPI_THREAD_SERIALIZED, &provided);
    for (int q = 0; q < 3; ++q) sigaction(kept[q], &saved[q], nullptr);
    if (rc != MPI_SUCCESS) throw std::runtime_error("MPI_Init_thread: MPI could not be started (multigrid needs it)");
    std::atexit([] {
      int finalized = 0;
      MPI_Finalized(&finalized);
      if (!finalized) MPI_Finalize();
    });
  });
}

std::vector<double> solve_multigrid(const LaplacianSystem& sys, const std::vector<double>& values, double tolerance,
                                    int max_iterations, MultigridReport& report, const std::vector<double>& initial) {
  const hpfvva::Grid& g = sys.grid;
  const std::int64_t n = g.size();
  if (static_cast<std::int64_t>(values.size()) != n)
    throw std::invalid_argument("solve_multigrid: one Dirichlet value per node expected");
  if (!initial.empty() && static_cast<std::int64_t>(initial.size()) != n)
    throw std::invalid_argument("solve_multigrid: one initial value per node expected");
  if (!(tolerance > 0.0 && tolerance < 1.0)) throw std::invalid_argument("solve_multigrid: tolerance must be in (0, 1)");
  ensure_mpi();
  const int dims = g.dims;
  // HYPRE orders a box x-fastest; the grid's node order is C order (the last axis fastest). HYPRE's axis d is
  // therefore the grid's axis dims - 1 - d, and the node array is the box's value array as it is.
  int lower[3] = {0, 0, 0}, upper[3] = {0, 0, 0};
  for (int d = 0; d < dims; ++d) upper[d] = static_cast<int>(g.shape[dims - 1 - d] - 1);
  const int entries = 1 + 2 * dims;
  // Stencil coefficients per node: entry 0 the centre, 1 + 2 a (-) and 2 + 2 a (+) along the grid's axis a.
  std::vector<double> coef(static_cast<std::size_t>(n) * entries, 0.0), rhs(n, 0.0), x0(n, 0.0);
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  for (std::int64_t i = 0; i < n; ++i)
    if (sys.unknown_of_node[i] < 0) {
      coef[static_cast<std::size_t>(i) * entries] = 1.0;
      rhs[i] = values[i];
      x0[i] = values[i];
    }
  const std::vector<double> b = sys.rhs(values);
  const SymmetricCsc& a = sys.matrix;
  for (std::int64_t j = 0; j < a.n; ++j) {
    const std::int64_t nj = sys.node_of_unknown[j];
    rhs[nj] = b[j];
    x0[nj] = initial.empty() ? 0.0 : initial[nj];
    for (std::int64_t k = a.colptr[j]; k < a.colptr[j + 1]; ++k) {
      const std::int64_t i = a.rowind[k];
      const std::int64_t ni = sys.node_of_unknown[i];
      if (i == j) {
        coef[static_cast<std::size_t>(nj) * entries] = a.values[k];
        continue;
      }
      const std::int64_t diff = nj - ni;  // ni < nj: ni lies at -stride along some axis of nj
      int axis = -1;
      for (int q = 0; q < dims; ++q)
        if (diff == stride[q]) axis = q;
      if (axis < 0) throw std::logic_error("solve_multigrid: the matrix is not a nearest-neighbour stencil");
      coef[static_cast<std::size_t>(nj) * entries + 1 + 2 * axis] = a.values[k];  // nj's - neighbour
      coef[static_cast<std::size_t>(ni) * entries + 2 + 2 * axis] = a.values[k];  // ni's + neighbour
    }
  }

  const MPI_Comm comm = MPI_COMM_SELF;
  Grid3 grid;
  check(HYPRE_StructGridCreate(comm, dims, &grid.h), "HYPRE_StructGridCreate");
  check(HYPRE_StructGridSetExtents(grid.h, lower, upper), "HYPRE_StructGridSetExtents");
  check(HYPRE_StructGridAssemble(grid.h), "HYPRE_StructGridAssemble");
  Stencil stencil;
  check(HYPRE_StructStencilCreate(dims, entries, &stencil.h), "HYPRE_StructStencilCreate");
  {
    int offset[3] = {0, 0, 0};
    check(HYPRE_StructStencilSetElement(stencil.h, 0, offset), "HYPRE_StructStencilSetElement");
    for (int axis = 0; axis < dims; ++axis)
      for (int side = 0; side < 2; ++side) {
        int off[3] = {0, 0, 0};
        off[dims - 1 - axis] = side == 0 ? -1 : 1;
        check(HYPRE_StructStencilSetElement(stencil.h, 1 + 2 * axis + side, off), "HYPRE_StructStencilSetElement");
      }
  }
  Matrix matrix;
  check(HYPRE_StructMatrixCreate(comm, grid.h, stencil.h, &matrix.h), "HYPRE_StructMatrixCreate");
  check(HYPRE_StructMatrixInitialize(matrix.h), "HYPRE_StructMatrixInitialize");
  std::vector<HYPRE_Int> which(entries);
  for (int e = 0; e < entries; ++e) which[e] = e;
  check(HYPRE_StructMatrixSetBoxValues(matrix.h, lower, upper, entries, which.data(), coef.data()),
        "HYPRE_StructMatrixSetBoxValues");
  check(HYPRE_StructMatrixAssemble(matrix.h), "HYPRE_StructMatrixAssemble");
  Vector bv, xv;
  check(HYPRE_StructVectorCreate(comm, grid.h, &bv.h), "HYPRE_StructVectorCreate");
  check(HYPRE_StructVectorCreate(comm, grid.h, &xv.h), "HYPRE_StructVectorCreate");
  check(HYPRE_StructVectorInitialize(bv.h), "HYPRE_StructVectorInitialize");
  check(HYPRE_StructVectorInitialize(xv.h), "HYPRE_StructVectorInitialize");
  check(HYPRE_StructVectorSetBoxValues(bv.h, lower, upper, rhs.data()), "HYPRE_StructVectorSetBoxValues");
  check(HYPRE_StructVectorSetBoxValues(xv.h, lower, upper, x0.data()), "HYPRE_StructVectorSetBoxValues");
  check(HYPRE_StructVectorAssemble(bv.h), "HYPRE_StructVectorAssemble");
  check(HYPRE_StructVectorAssemble(xv.h), "HYPRE_StructVectorAssemble");

  Pcg pcg;
  Pfmg pfmg;
  check(HYPRE_StructPCGCreate(comm, &pcg.h), "HYPRE_StructPCGCreate");
  check(HYPRE_StructPCGSetTol(pcg.h, tolerance), "HYPRE_StructPCGSetTol");
  check(HYPRE_StructPCGSetTwoNorm(pcg.h, 1), "HYPRE_StructPCGSetTwoNorm");
  check(HYPRE_StructPCGSetMaxIter(pcg.h, max_iterations), "HYPRE_StructPCGSetMaxIter");
  check(HYPRE_StructPFMGCreate(comm, &pfmg.h), "HYPRE_StructPFMGCreate");
  check(HYPRE_StructPFMGSetMaxIter(pfmg.h, 1), "HYPRE_StructPFMGSetMaxIter");
  check(HYPRE_StructPFMGSetTol(pfmg.h, 0.0), "HYPRE_StructPFMGSetTol");
  check(HYPRE_StructPFMGSetZeroGuess(pfmg.h), "HYPRE_StructPFMGSetZeroGuess");
  check(HYPRE_StructPFMGSetRelaxType(pfmg.h, 2), "HYPRE_StructPFMGSetRelaxType");  // symmetric red-black GS
  check(HYPRE_StructPFMGSetNumPreRelax(pfmg.h, 1), "HYPRE_StructPFMGSetNumPreRelax");
  check(HYPRE_StructPFMGSetNumPostRelax(pfmg.h, 1), "HYPRE_StructPFMGSetNumPostRelax");
  check(HYPRE_StructPCGSetPrecond(pcg.h, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, pfmg.h),
        "HYPRE_StructPCGSetPrecond");
  check(HYPRE_StructPCGSetup(pcg.h, matrix.h, bv.h, xv.h), "HYPRE_StructPCGSetup");
  const HYPRE_Int solved = HYPRE_StructPCGSolve(pcg.h, matrix.h, bv.h, xv.h);
  HYPRE_Int its = 0;
  HYPRE_Real res = 0.0;
  check(HYPRE_StructPCGGetNumIterations(pcg.h, &its), "HYPRE_StructPCGGetNumIterations");
  check(HYPRE_StructPCGGetFinalRelativeResidualNorm(pcg.h, &res), "HYPRE_StructPCGGetFinalRelativeResidualNorm");
  report.iterations = static_cast<int>(its);
  report.relative_residual = static_cast<double>(res);
  report.converged = res <= tolerance && std::isfinite(res);
  if (solved != 0 && !HYPRE_CheckError(solved, HYPRE_ERROR_CONV)) check(solved, "HYPRE_StructPCGSolve");
  HYPRE_ClearAllErrors();
  std::vector<double> out(n);
  check(HYPRE_StructVectorGetBoxValues(xv.h, lower, upper, out.data()), "HYPRE_StructVectorGetBoxValues");
  return out;
}

}  // namespace hpfvva
