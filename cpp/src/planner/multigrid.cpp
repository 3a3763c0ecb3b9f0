#include "hpfvva/planner/multigrid.hpp"

#include <HYPRE_struct_ls.h>
#include <mpi.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <mutex>
#include <sstream>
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
void check_mpi(int code, const char* function) {
  if (code != MPI_SUCCESS) throw std::runtime_error(std::string(function) + ": MPI error " + std::to_string(code));
}

// RAII owner of one HYPRE Struct object: its handle and the function that destroys it.
template <class Handle, HYPRE_Int (*Destroy)(Handle)>
struct Owned {
  Handle h = nullptr;
  Owned() = default;
  Owned(const Owned&) = delete;
  Owned& operator=(const Owned&) = delete;
  ~Owned() { reset(); }
  void reset() {
    if (h) Destroy(h);
    h = nullptr;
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

MpiWorld mpi_world() {
  ensure_mpi();
  MpiWorld w;
  check_mpi(MPI_Comm_rank(MPI_COMM_WORLD, &w.rank), "MPI_Comm_rank");
  check_mpi(MPI_Comm_size(MPI_COMM_WORLD, &w.size), "MPI_Comm_size");
  return w;
}

MpiRefusal mpi_first_refusal(bool refused, const std::string& message) {
  const MpiWorld w = mpi_world();
  MpiRefusal out;
  int mine = refused ? w.rank : w.size, first = w.size;
  check_mpi(MPI_Allreduce(&mine, &first, 1, MPI_INT, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce");
  if (first == w.size) return out;
  int length = w.rank == first ? static_cast<int>(message.size()) : 0;
  check_mpi(MPI_Bcast(&length, 1, MPI_INT, first, MPI_COMM_WORLD), "MPI_Bcast");
  std::string text = w.rank == first ? message : std::string(static_cast<std::size_t>(length), '\0');
  if (length > 0) check_mpi(MPI_Bcast(text.data(), length, MPI_CHAR, first, MPI_COMM_WORLD), "MPI_Bcast");
  out.rank = first;
  out.message = std::move(text);
  return out;
}

Slabs Slabs::of(std::int64_t planes, const MpiWorld& world) {
  Slabs s;
  // Distributed only over a world of several ranks (mpiexec -n N); slabs of at least two planes each.
  const int usable = static_cast<int>(std::min<std::int64_t>(world.size, std::max<std::int64_t>(1, planes / 2)));
  if (world.size > 1 && usable > 1) {
    s.rank = world.rank;
    s.size = world.size;
  }
  s.lo.assign(s.size, planes);
  s.hi.assign(s.size, planes);
  for (int r = 0; r < s.size && r < usable; ++r) {  // rank r >= usable holds an empty slab
    s.lo[r] = planes * r / usable;
    s.hi[r] = planes * (r + 1) / usable;
  }
  if (s.size == 1) s.lo[0] = 0, s.hi[0] = planes;
  return s;
}

Slabs Slabs::running(std::int64_t planes) {
  int running = 0, finalized = 0;
  MPI_Initialized(&running);
  MPI_Finalized(&finalized);
  if (!running || finalized) return of(planes, MpiWorld{});
  return of(planes, mpi_world());
}

namespace {
template <class T>
void gather_slabs_of(std::vector<T>& v, const Slabs& s, std::int64_t plane, MPI_Datatype type) {
  if (!s.distributed()) return;
  std::vector<int> counts(s.size), displs(s.size);
  for (int r = 0; r < s.size; ++r) {
    counts[r] = static_cast<int>((s.hi[r] - s.lo[r]) * plane);
    displs[r] = static_cast<int>(s.lo[r] * plane);
  }
  check_mpi(
      MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, v.data(), counts.data(), displs.data(), type, MPI_COMM_WORLD),
      "MPI_Allgatherv");
}
}  // namespace

void gather_slabs(std::vector<std::uint8_t>& v, const Slabs& s, std::int64_t plane) {
  gather_slabs_of(v, s, plane, MPI_UINT8_T);
}
void gather_slabs(std::vector<double>& v, const Slabs& s, std::int64_t plane) {
  gather_slabs_of(v, s, plane, MPI_DOUBLE);
}

struct MultigridSolver::Impl {
  Grid g;
  double tolerance;
  int max_iterations;
  MPI_Comm comm = MPI_COMM_SELF;
  int rank = 0, size = 1;
  int dims = 2, entries = 3;         // the centre and the (-) neighbour along each axis: symmetric storage
  std::int64_t plane = 1;            // nodes per index of the grid's first axis
  std::int64_t first = 0, last = 0;  // this rank's slab: first-axis indices [first, last)
  std::vector<int> counts, displs;   // per rank: nodes and offsets of its slab (the all-gather)
  Slabs slabs;                       // the split over the ranks
  std::vector<std::uint8_t> dirichlet;
  bool open = false;
  std::vector<double> conductivity;
  bool ready = false;  // an operator is set
  Owned<HYPRE_StructGrid, HYPRE_StructGridDestroy> grid;
  Owned<HYPRE_StructStencil, HYPRE_StructStencilDestroy> stencil;
  Owned<HYPRE_StructMatrix, HYPRE_StructMatrixDestroy> matrix;
  Owned<HYPRE_StructVector, HYPRE_StructVectorDestroy> b, x;
  Owned<HYPRE_StructSolver, HYPRE_StructPCGDestroy> pcg;
  Owned<HYPRE_StructSolver, HYPRE_StructPFMGDestroy> pfmg;

  // HYPRE orders a box x-fastest; the grid's node order is C order (the last axis fastest). HYPRE's axis d is
  // therefore the grid's axis dims - 1 - d, and a box's value array is its nodes in the grid's order.
  // The grid-index box [lo, hi] (inclusive) as HYPRE's extents.
  void box(const Index3& lo, const Index3& hi, int lower[3], int upper[3]) const {
    for (int d = 0; d < 3; ++d) lower[d] = upper[d] = 0;
    for (int d = 0; d < dims; ++d) {
      lower[d] = static_cast<int>(lo[dims - 1 - d]);
      upper[d] = static_cast<int>(hi[dims - 1 - d]);
    }
  }
  // This rank's slab, first-axis indices [first, last).
  void slab(int lower[3], int upper[3]) const {
    box({first, 0, 0}, {last - 1, g.shape[1] - 1, g.shape[2] - 1}, lower, upper);
  }

  double edge_weight(std::int64_t a, std::int64_t nb, int axis, const Index3& ia) const {
    double w = edge_conductance(conductivity, g.size(), a, nb, axis);
    if (open)
      for (int k = 0; k < dims; ++k)
        if (k != axis && (ia[k] == 0 || ia[k] == g.shape[k] - 1)) w *= 0.5;
    return w;
  }

  // Stencil rows of the nodes in the index box [lo, hi] (inclusive) within this rank's slab, in chunks of
  // first-axis planes (a bounded buffer), handed to HYPRE.
  void fill_rows(Index3 lo, Index3 hi) {
    lo[0] = std::max<std::int64_t>(lo[0], first);
    hi[0] = std::min<std::int64_t>(hi[0], last - 1);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max<std::int64_t>(lo[k], 0);
      hi[k] = std::min<std::int64_t>(hi[k], g.shape[k] - 1);
    }
    if (lo[0] > hi[0] || lo[1] > hi[1] || lo[2] > hi[2]) return;
    const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
    const int e = entries;
    std::vector<HYPRE_Int> which(e);
    for (int q = 0; q < e; ++q) which[q] = q;
    const std::int64_t per_plane = (hi[1] - lo[1] + 1) * (hi[2] - lo[2] + 1);
    const std::int64_t chunk = std::max<std::int64_t>(1, (1 << 20) / per_plane);
    std::vector<double> coef;
    for (std::int64_t a0 = lo[0]; a0 <= hi[0]; a0 += chunk) {
      const std::int64_t a1 = std::min(hi[0], a0 + chunk - 1);
      coef.assign(static_cast<std::size_t>((a1 - a0 + 1) * per_plane * e), 0.0);
      std::size_t q = 0;
      // HYPRE's box order: its axis 0 (the grid's last) fastest, i.e. the grid's C order within the box.
      for (std::int64_t i0 = a0; i0 <= a1; ++i0)
        for (std::int64_t i1 = lo[1]; i1 <= hi[1]; ++i1)
          for (std::int64_t i2 = lo[2]; i2 <= hi[2]; ++i2, q += e) {
            const std::int64_t i = g.index(i0, i1, i2);
            double* row = &coef[q];
            if (dirichlet[i]) {
              row[0] = 1.0;  // an identity row (its couplings, stored at its (+) neighbours, are 0 there)
              continue;
            }
            const Index3 ia{i0, i1, i2};
            double diag = 0.0;
            for (int k = 0; k < dims; ++k)
              for (int side = 0; side < 2; ++side) {
                const bool inside = side == 0 ? ia[k] > 0 : ia[k] + 1 < g.shape[k];
                if (!inside) continue;
                const std::int64_t nb = side == 0 ? i - stride[k] : i + stride[k];
                const double w = edge_weight(i, nb, k, ia);
                diag += w;
                // A Dirichlet neighbour: the right-hand side. The (+) coupling is the (+) neighbour's (-) entry.
                if (side == 0 && !dirichlet[nb]) row[1 + k] = -w;
              }
            row[0] = diag;
          }
      int lower[3], upper[3];
      box({a0, lo[1], lo[2]}, {a1, hi[1], hi[2]}, lower, upper);
      check(HYPRE_StructMatrixSetBoxValues(matrix.h, lower, upper, e, which.data(), coef.data()),
            "HYPRE_StructMatrixSetBoxValues");
    }
  }

  // CG from x0 on the right-hand side rhs (both this rank's slab), to `tol`; the solution on the whole grid.
  // `strict`: a CG that stops short of tol throws; otherwise report.converged says so.
  std::vector<double> run(const std::vector<double>& rhs, const std::vector<double>& x0, double tol, bool strict,
                          MultigridReport& report) {
    const std::int64_t n = g.size(), begin = first * plane, end = last * plane;
    if (tol != tolerance) check(HYPRE_StructPCGSetTol(pcg.h, tol), "HYPRE_StructPCGSetTol");
    if (end > begin) {
      int lower[3], upper[3];
      slab(lower, upper);
      check(HYPRE_StructVectorSetBoxValues(b.h, lower, upper, const_cast<double*>(rhs.data())),
            "HYPRE_StructVectorSetBoxValues");
      check(HYPRE_StructVectorSetBoxValues(x.h, lower, upper, const_cast<double*>(x0.data())),
            "HYPRE_StructVectorSetBoxValues");
    }
    check(HYPRE_StructVectorAssemble(b.h), "HYPRE_StructVectorAssemble");
    check(HYPRE_StructVectorAssemble(x.h), "HYPRE_StructVectorAssemble");
    const HYPRE_Int solved = HYPRE_StructPCGSolve(pcg.h, matrix.h, b.h, x.h);
    // HYPRE's error flag is global and sticky: a CG that stopped short (HYPRE_ERROR_CONV) must be cleared before
    // the queries below, or they report it as their own failure. Any other error is one.
    if (solved != 0 && !HYPRE_CheckError(solved, HYPRE_ERROR_CONV)) check(solved, "HYPRE_StructPCGSolve");
    HYPRE_ClearAllErrors();
    if (tol != tolerance) check(HYPRE_StructPCGSetTol(pcg.h, tolerance), "HYPRE_StructPCGSetTol");
    HYPRE_Int its = 0;
    HYPRE_Real res = 0.0;
    check(HYPRE_StructPCGGetNumIterations(pcg.h, &its), "HYPRE_StructPCGGetNumIterations");
    check(HYPRE_StructPCGGetFinalRelativeResidualNorm(pcg.h, &res), "HYPRE_StructPCGGetFinalRelativeResidualNorm");
    report.iterations = static_cast<int>(its);
    report.relative_residual = static_cast<double>(res);
    report.converged = res <= tol && std::isfinite(res);
    if (!report.converged && strict) {
      std::ostringstream msg;
      msg << "MultigridSolver::solve: the CG iteration did not reach the relative residual " << tol << " in "
          << max_iterations << " iterations (it reached " << res << ")";
      throw std::runtime_error(msg.str());
    }
    std::vector<double> out(static_cast<std::size_t>(n), 0.0);
    if (end > begin) {
      int lower[3], upper[3];
      slab(lower, upper);
      check(HYPRE_StructVectorGetBoxValues(x.h, lower, upper, out.data() + begin), "HYPRE_StructVectorGetBoxValues");
    }
    if (size > 1)
      check_mpi(MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, out.data(), counts.data(), displs.data(), MPI_DOUBLE,
                               comm),
                "MPI_Allgatherv");
    return out;
  }

  // apply()'s rows over the first-axis indices [a0, a1), the rest of out and magnitude 0.
  void apply_range(const std::vector<double>& v, std::int64_t a0, std::int64_t a1, std::vector<double>& out,
                   std::vector<double>& magnitude, const char* function) const;

  void create_solver() {
    pcg.reset();
    pfmg.reset();
    check(HYPRE_StructPCGCreate(comm, &pcg.h), "HYPRE_StructPCGCreate");
    check(HYPRE_StructPCGSetTol(pcg.h, tolerance), "HYPRE_StructPCGSetTol");
    check(HYPRE_StructPCGSetTwoNorm(pcg.h, 1), "HYPRE_StructPCGSetTwoNorm");
    check(HYPRE_StructPCGSetMaxIter(pcg.h, max_iterations), "HYPRE_StructPCGSetMaxIter");
    check(HYPRE_StructPFMGCreate(comm, &pfmg.h), "HYPRE_StructPFMGCreate");
    check(HYPRE_StructPFMGSetMaxIter(pfmg.h, 1), "HYPRE_StructPFMGSetMaxIter");
    check(HYPRE_StructPFMGSetTol(pfmg.h, 0.0), "HYPRE_StructPFMGSetTol");
    check(HYPRE_StructPFMGSetZeroGuess(pfmg.h), "HYPRE_StructPFMGSetZeroGuess");
    // One V(1,1)-cycle of symmetric red-black Gauss-Seidel, Galerkin coarse operators, relaxation skipped where
    // the semi-coarsening allows (HYPRE's default): of the variants measured at 129^3 (weighted Jacobi, V(2,2),
    // non-Galerkin, no skipping) the fastest.
    check(HYPRE_StructPFMGSetRelaxType(pfmg.h, 2), "HYPRE_StructPFMGSetRelaxType");
    check(HYPRE_StructPFMGSetRAPType(pfmg.h, 0), "HYPRE_StructPFMGSetRAPType");
    check(HYPRE_StructPFMGSetSkipRelax(pfmg.h, 1), "HYPRE_StructPFMGSetSkipRelax");
    check(HYPRE_StructPFMGSetNumPreRelax(pfmg.h, 1), "HYPRE_StructPFMGSetNumPreRelax");
    check(HYPRE_StructPFMGSetNumPostRelax(pfmg.h, 1), "HYPRE_StructPFMGSetNumPostRelax");
    check(HYPRE_StructPCGSetPrecond(pcg.h, HYPRE_StructPFMGSolve, HYPRE_StructPFMGSetup, pfmg.h),
          "HYPRE_StructPCGSetPrecond");
  }
};

MultigridSolver::MultigridSolver(const Grid& grid, double tolerance, int max_iterations) : impl_(new Impl) {
  if (!(tolerance > 0.0 && tolerance < 1.0))
    throw std::invalid_argument("MultigridSolver: tolerance must be in (0, 1)");
  if (grid.size() > std::int64_t{2147483647}) throw std::invalid_argument("MultigridSolver: more than 2^31 nodes");
  ensure_mpi();
  Impl& m = *impl_;
  m.g = grid;
  m.tolerance = tolerance;
  m.max_iterations = max_iterations;
  m.dims = grid.dims;
  m.entries = 1 + grid.dims;
  m.plane = grid.shape[1] * grid.shape[2];
  m.slabs = Slabs::of(grid.shape[0], mpi_world());
  if (m.slabs.distributed()) {
    m.comm = MPI_COMM_WORLD;
    m.rank = m.slabs.rank;
    m.size = m.slabs.size;
  }
  m.counts.assign(m.size, 0);
  m.displs.assign(m.size, 0);
  for (int r = 0; r < m.size; ++r) {
    m.counts[r] = static_cast<int>((m.slabs.hi[r] - m.slabs.lo[r]) * m.plane);
    m.displs[r] = static_cast<int>(m.slabs.lo[r] * m.plane);
  }
  m.first = m.slabs.lo[m.rank];
  m.last = m.slabs.hi[m.rank];
  check(HYPRE_StructGridCreate(m.comm, m.dims, &m.grid.h), "HYPRE_StructGridCreate");
  if (m.last > m.first) {
    int lower[3], upper[3];
    m.slab(lower, upper);
    check(HYPRE_StructGridSetExtents(m.grid.h, lower, upper), "HYPRE_StructGridSetExtents");
  }
  check(HYPRE_StructGridAssemble(m.grid.h), "HYPRE_StructGridAssemble");
  check(HYPRE_StructStencilCreate(m.dims, m.entries, &m.stencil.h), "HYPRE_StructStencilCreate");
  int centre[3] = {0, 0, 0};
  check(HYPRE_StructStencilSetElement(m.stencil.h, 0, centre), "HYPRE_StructStencilSetElement");
  // Entry 0 the centre, 1 + a the (-) neighbour along the grid's axis a. The operator is symmetric (identity rows
  // with their couplings zeroed on both sides), so HYPRE stores this half only. In a standalone HYPRE program at
  // 129^3 that took 0.24 s a CG iteration against 0.27 s with the full 7-point stencil, and a peak of 468 MiB
  // against 617 MiB (docs/benchmarks.md).
  for (int axis = 0; axis < m.dims; ++axis) {
    int off[3] = {0, 0, 0};
    off[m.dims - 1 - axis] = -1;
    check(HYPRE_StructStencilSetElement(m.stencil.h, 1 + axis, off), "HYPRE_StructStencilSetElement");
  }
  check(HYPRE_StructMatrixCreate(m.comm, m.grid.h, m.stencil.h, &m.matrix.h), "HYPRE_StructMatrixCreate");
  check(HYPRE_StructMatrixSetSymmetric(m.matrix.h, 1), "HYPRE_StructMatrixSetSymmetric");
  check(HYPRE_StructMatrixInitialize(m.matrix.h), "HYPRE_StructMatrixInitialize");
  check(HYPRE_StructVectorCreate(m.comm, m.grid.h, &m.b.h), "HYPRE_StructVectorCreate");
  check(HYPRE_StructVectorCreate(m.comm, m.grid.h, &m.x.h), "HYPRE_StructVectorCreate");
  check(HYPRE_StructVectorInitialize(m.b.h), "HYPRE_StructVectorInitialize");
  check(HYPRE_StructVectorInitialize(m.x.h), "HYPRE_StructVectorInitialize");
}

MultigridSolver::~MultigridSolver() = default;

int MultigridSolver::ranks() const { return impl_->size; }

void MultigridSolver::set_operator(const std::vector<std::uint8_t>& dirichlet, bool open,
                                   const std::vector<double>& conductivity) {
  Impl& m = *impl_;
  const Grid& g = m.g;
  const std::int64_t n = g.size();
  if (static_cast<std::int64_t>(dirichlet.size()) != n)
    throw std::invalid_argument("MultigridSolver::set_operator: one Dirichlet flag per node expected");
  if (!conductivity_size_ok(conductivity.size(), n, g.dims))
    throw std::invalid_argument(
        "MultigridSolver::set_operator: one conductivity per node (or per node and axis) expected");
  m.dirichlet = dirichlet;
  m.open = open;
  m.conductivity = conductivity;
  Index3 lower{0, 0, 0}, upper{g.shape[0] - 1, g.shape[1] - 1, g.shape[2] - 1};
  m.fill_rows(lower, upper);
  check(HYPRE_StructMatrixAssemble(m.matrix.h), "HYPRE_StructMatrixAssemble");
  // The multigrid hierarchy depends on the operator: a new set-up (the grid, matrix and vectors are kept).
  m.create_solver();
  check(HYPRE_StructPCGSetup(m.pcg.h, m.matrix.h, m.b.h, m.x.h), "HYPRE_StructPCGSetup");
  m.ready = true;
}

void MultigridSolver::update_rows(const std::vector<std::uint8_t>& dirichlet, const Index3& lower, const Index3& upper,
                                  bool setup) {
  Impl& m = *impl_;
  if (!m.ready) throw std::logic_error("MultigridSolver::update_rows: no operator set");
  if (dirichlet.size() != m.dirichlet.size())
    throw std::invalid_argument("MultigridSolver::update_rows: one Dirichlet flag per node expected");
  m.dirichlet = dirichlet;
  m.fill_rows(lower, upper);
  check(HYPRE_StructMatrixAssemble(m.matrix.h), "HYPRE_StructMatrixAssemble");  // collective: the ghost values
  if (setup) {
    m.create_solver();
    check(HYPRE_StructPCGSetup(m.pcg.h, m.matrix.h, m.b.h, m.x.h), "HYPRE_StructPCGSetup");
  }
}

std::vector<double> MultigridSolver::solve(const std::vector<double>& values, MultigridReport& report,
                                           const std::vector<double>& initial) {
  Impl& m = *impl_;
  const Grid& g = m.g;
  const std::int64_t n = g.size();
  if (!m.ready) throw std::logic_error("MultigridSolver::solve: no operator set");
  if (static_cast<std::int64_t>(values.size()) != n)
    throw std::invalid_argument("MultigridSolver::solve: one Dirichlet value per node expected");
  if (!initial.empty() && static_cast<std::int64_t>(initial.size()) != n)
    throw std::invalid_argument("MultigridSolver::solve: one initial value per node expected");
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  const std::int64_t begin = m.first * m.plane, end = m.last * m.plane;
  std::vector<double> rhs(static_cast<std::size_t>(end - begin), 0.0), x0(static_cast<std::size_t>(end - begin), 0.0);
  for (std::int64_t i = begin; i < end; ++i) {
    const std::size_t q = static_cast<std::size_t>(i - begin);
    if (m.dirichlet[i]) {
      rhs[q] = x0[q] = values[i];
    } else if (!initial.empty()) {
      x0[q] = initial[i];
    }
  }
  // A free node's right-hand side: its edges to Dirichlet nodes of nonzero value (the goal, a remainder's ring),
  // scattered from those nodes (few) rather than gathered by every node. An edge's weight is the same seen from
  // either end (its halving on an open boundary depends on the axes across it, which both ends share).
  for (std::int64_t i = 0; i < n; ++i) {
    if (!m.dirichlet[i] || values[i] == 0.0) continue;
    const Index3 ia = g.unravel(i);
    for (int k = 0; k < m.dims; ++k)
      for (int side = 0; side < 2; ++side) {
        const bool inside = side == 0 ? ia[k] > 0 : ia[k] + 1 < g.shape[k];
        if (!inside) continue;
        const std::int64_t nb = side == 0 ? i - stride[k] : i + stride[k];
        if (nb < begin || nb >= end || m.dirichlet[nb]) continue;
        rhs[static_cast<std::size_t>(nb - begin)] += m.edge_weight(i, nb, k, ia) * values[i];
      }
  }
  return m.run(rhs, x0, m.tolerance, true, report);
}

std::vector<double> MultigridSolver::solve_source(const std::vector<double>& source, double tolerance,
                                                  MultigridReport& report) {
  Impl& m = *impl_;
  const std::int64_t n = m.g.size();
  if (!m.ready) throw std::logic_error("MultigridSolver::solve_source: no operator set");
  if (static_cast<std::int64_t>(source.size()) != n)
    throw std::invalid_argument("MultigridSolver::solve_source: one source value per node expected");
  if (!(tolerance > 0.0 && tolerance < 1.0))
    throw std::invalid_argument("MultigridSolver::solve_source: tolerance must be in (0, 1)");
  const std::int64_t begin = m.first * m.plane, end = m.last * m.plane;
  std::vector<double> rhs(static_cast<std::size_t>(end - begin), 0.0), x0(rhs.size(), 0.0);
  for (std::int64_t i = begin; i < end; ++i)
    if (!m.dirichlet[i]) rhs[static_cast<std::size_t>(i - begin)] = source[i];
  return m.run(rhs, x0, tolerance, false, report);
}

namespace {
// The rows of apply() at the free nodes of first-axis indices [a0, a1): node by node in the grid's order, its
// index and position kept by the loops (no division per node).
template <class Weight>
void apply_rows(const Grid& g, int dims, const std::vector<std::uint8_t>& dirichlet, const std::vector<double>& v,
                std::int64_t a0, std::int64_t a1, const Weight& weight, std::vector<double>& out,
                std::vector<double>& magnitude) {
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  for (std::int64_t i0 = a0; i0 < a1; ++i0)
    for (std::int64_t i1 = 0; i1 < g.shape[1]; ++i1) {
      std::int64_t i = i0 * stride[0] + i1 * stride[1];
      for (std::int64_t i2 = 0; i2 < g.shape[2]; ++i2, ++i) {
        if (dirichlet[i]) continue;
        const Index3 ia{i0, i1, i2};
        double sum = 0.0, mag = 0.0;
        for (int k = 0; k < dims; ++k)
          for (int side = 0; side < 2; ++side) {
            const bool inside = side == 0 ? ia[k] > 0 : ia[k] + 1 < g.shape[k];
            if (!inside) continue;
            const std::int64_t nb = side == 0 ? i - stride[k] : i + stride[k];
            const double w = weight(i, nb, k, ia);
            sum += w * (v[i] - v[nb]);
            mag += w * (std::abs(v[i]) + std::abs(v[nb]));
          }
        out[i] = sum;
        magnitude[i] = mag;
      }
    }
}
}  // namespace

void MultigridSolver::Impl::apply_range(const std::vector<double>& v, std::int64_t a0, std::int64_t a1,
                                        std::vector<double>& out, std::vector<double>& magnitude,
                                        const char* function) const {
  const Impl& m = *this;
  const std::int64_t n = m.g.size();
  if (static_cast<std::int64_t>(v.size()) != n)
    throw std::invalid_argument(std::string(function) + ": one value per node expected");
  out.assign(static_cast<std::size_t>(n), 0.0);
  magnitude.assign(static_cast<std::size_t>(n), 0.0);
  apply_rows(
      m.g, m.dims, m.dirichlet, v, a0, a1,
      [&m](std::int64_t a, std::int64_t nb, int axis, const Index3& ia) { return m.edge_weight(a, nb, axis, ia); }, out,
      magnitude);
}

void MultigridSolver::apply(const std::vector<double>& v, std::vector<double>& out,
                            std::vector<double>& magnitude) const {
  impl_->apply_range(v, 0, impl_->g.shape[0], out, magnitude, "MultigridSolver::apply");
}

void MultigridSolver::apply_split(const std::vector<double>& v, std::vector<double>& out,
                                  std::vector<double>& magnitude) const {
  const Impl& m = *impl_;
  m.apply_range(v, m.first, m.last, out, magnitude, "MultigridSolver::apply_split");
  gather_slabs(out, m.slabs, m.plane);
  gather_slabs(magnitude, m.slabs, m.plane);
}

const Slabs& MultigridSolver::slabs() const { return impl_->slabs; }

const Grid& MultigridSolver::grid() const { return impl_->g; }

double MultigridSolver::apply_row(const std::vector<double>& v, std::int64_t i, double& magnitude,
                                  double& diagonal) const {
  const Impl& m = *impl_;
  const Grid& g = m.g;
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  const Index3 ia = g.unravel(i);
  double sum = 0.0, mag = 0.0, diag = 0.0;
  for (int k = 0; k < m.dims; ++k)
    for (int side = 0; side < 2; ++side) {
      const bool inside = side == 0 ? ia[k] > 0 : ia[k] + 1 < g.shape[k];
      if (!inside) continue;
      const std::int64_t nb = side == 0 ? i - stride[k] : i + stride[k];
      const double w = m.edge_weight(i, nb, k, ia);
      sum += w * (v[i] - v[nb]);
      mag += w * (std::abs(v[i]) + std::abs(v[nb]));
      diag += w;
    }
  magnitude = mag;
  diagonal = diag;
  return sum;
}

int MultigridSolver::neighbours(std::int64_t i, std::int64_t out[6]) const {
  const Grid& g = impl_->g;
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  const Index3 ia = g.unravel(i);
  int count = 0;
  for (int k = 0; k < impl_->dims; ++k) {
    if (ia[k] > 0) out[count++] = i - stride[k];
    if (ia[k] + 1 < g.shape[k]) out[count++] = i + stride[k];
  }
  return count;
}

const std::vector<std::uint8_t>& MultigridSolver::dirichlet() const { return impl_->dirichlet; }

std::vector<double> solve_multigrid(const LaplacianSystem& sys, const std::vector<double>& values, double tolerance,
                                    int max_iterations, MultigridReport& report, const std::vector<double>& initial) {
  const std::int64_t n = sys.grid.size();
  if (static_cast<std::int64_t>(values.size()) != n)
    throw std::invalid_argument("solve_multigrid: one Dirichlet value per node expected");
  std::vector<std::uint8_t> dirichlet(static_cast<std::size_t>(n));
  for (std::int64_t i = 0; i < n; ++i) dirichlet[i] = sys.unknown_of_node[i] < 0;
  MultigridSolver solver(sys.grid, tolerance, max_iterations);
  solver.set_operator(dirichlet, sys.open_boundary, sys.conductivity);
  return solver.solve(values, report, initial);
}

}  // namespace hpfvva
