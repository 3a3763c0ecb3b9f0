#include "hpfvva/planner/potential.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "hpfvva/errors.hpp"
#include "hpfvva/planner/multigrid.hpp"

namespace hpfvva {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
std::array<std::int64_t, 3> strides(const Grid& g) { return {g.shape[1] * g.shape[2], g.shape[2], 1}; }

const char* ordering_name(int o) {
  switch (o) {
    case CHOLMOD_NATURAL:
      return "natural";
    case CHOLMOD_AMD:
      return "amd";
    case CHOLMOD_METIS:
      return "metis";
    case CHOLMOD_NESDIS:
      return "nesdis";
    case CHOLMOD_COLAMD:
      return "colamd";
    case CHOLMOD_GIVEN:
      return "grid nested dissection";
    default:
      return "other";
  }
}

// The index box of the nodes flagged in `mask`, grown by one node on every side (clipped to the grid).
struct Box {
  Index3 lo{0, 0, 0}, hi{-1, -1, -1};
};
Box deep_box(const Grid& g, const std::vector<std::uint8_t>& mask) {
  Box b;
  b.lo = {g.shape[0], g.shape[1], g.shape[2]};
  b.hi = {-1, -1, -1};
  for (std::int64_t i0 = 0, i = 0; i0 < g.shape[0]; ++i0)
    for (std::int64_t i1 = 0; i1 < g.shape[1]; ++i1)
      for (std::int64_t i2 = 0; i2 < g.shape[2]; ++i2, ++i)
        if (mask[i]) {
          const Index3 a{i0, i1, i2};
          for (int k = 0; k < 3; ++k) {
            b.lo[k] = std::min(b.lo[k], a[k]);
            b.hi[k] = std::max(b.hi[k], a[k]);
          }
        }
  for (int k = 0; k < 3; ++k) {
    b.lo[k] = std::max<std::int64_t>(0, b.lo[k] - 1);
    b.hi[k] = std::min<std::int64_t>(g.shape[k] - 1, b.hi[k] + 1);
  }
  return b;
}
// A box of the grid as a grid of its own, with node arrays copied in and out. The box holds every neighbour of
// its unknowns (grown by one), and a face of the box is a face of the grid wherever an unknown lies on it, so
// the stencil on the sub-grid (an open boundary's halved edges included) is the grid's own.
struct SubGrid {
  Grid grid;
  Box box;
  SubGrid(const Grid& g, const Box& b) : box(b), full(g) {
    grid = g;
    grid.shape = {b.hi[0] - b.lo[0] + 1, b.hi[1] - b.lo[1] + 1, b.hi[2] - b.lo[2] + 1};
    const Vec3 p = g.node(g.index(b.lo[0], b.lo[1], b.lo[2]));
    for (int k = 0; k < 3; ++k) {
      grid.lower[k] = k < g.dims ? p[k] : g.lower[k];
      grid.upper[k] = k < g.dims ? p[k] + static_cast<double>(grid.shape[k] - 1) * g.spacing : g.upper[k];
    }
  }
  template <class T>
  std::vector<T> take(const std::vector<T>& v) const {
    std::vector<T> out(static_cast<std::size_t>(grid.size()));
    std::size_t q = 0;
    for (std::int64_t i0 = box.lo[0]; i0 <= box.hi[0]; ++i0)
      for (std::int64_t i1 = box.lo[1]; i1 <= box.hi[1]; ++i1)
        for (std::int64_t i2 = box.lo[2]; i2 <= box.hi[2]; ++i2) out[q++] = v[full.index(i0, i1, i2)];
    return out;
  }
  // Per node (isotropic) or per node and axis, axis-major.
  std::vector<double> take_conductivity(const std::vector<double>& s) const {
    if (s.empty()) return {};
    const std::int64_t n = full.size();
    const std::int64_t axes = static_cast<std::int64_t>(s.size()) / n;
    std::vector<double> out;
    out.reserve(static_cast<std::size_t>(axes * grid.size()));
    for (std::int64_t a = 0; a < axes; ++a) {
      const std::vector<double> one(s.begin() + a * n, s.begin() + (a + 1) * n);
      const std::vector<double> part = take(one);
      out.insert(out.end(), part.begin(), part.end());
    }
    return out;
  }
  // Sub-grid values back on the whole grid (0 outside the box).
  template <class T>
  std::vector<T> put(const std::vector<T>& v, std::int64_t n) const {
    std::vector<T> out(static_cast<std::size_t>(n), T{});
    std::size_t q = 0;
    for (std::int64_t i0 = box.lo[0]; i0 <= box.hi[0]; ++i0)
      for (std::int64_t i1 = box.lo[1]; i1 <= box.hi[1]; ++i1)
        for (std::int64_t i2 = box.lo[2]; i2 <= box.hi[2]; ++i2) out[full.index(i0, i1, i2)] = v[q++];
    return out;
  }

 private:
  const Grid& full;
};

}  // namespace

// Certified depth (docs/planner.md). With v = x and the Dirichlet nodes at their values, r_i = -(L v)_i is the
// residual b - A x at free node i; |W - x| = |A^{-1} r|. A g >= |r| at every free node with g >= 0 on the
// Dirichlet nodes gives A (g -+ (W - x)) >= 0 there, and (A an M-matrix, its inverse nonnegative) g >= |W - x|.
// g: the CG solution of A g = 2 |r| (the factor 2 is slack for that solve's own error), clipped at 0; where A g
// still falls short of |r| the node's g is raised until it does (its neighbours checked again), and c = max
// |r| / A g (at most 1 once repaired) scales g into the bound. Every |r| and A g carries its rounding (see kTiny).
bool certify(MultigridSolver& solver, const std::vector<double>& values, std::vector<double>& x, double tolerance,
             Certificate& out) {
  const std::vector<std::uint8_t>& dirichlet = solver.dirichlet();
  const std::int64_t n = static_cast<std::int64_t>(x.size());
  // Rounding: 16 eps of the row's magnitude (a row is at most 13 operations, each off by half an ulp), and where a
  // result falls below the normal range, at most half the smallest subnormal an operation: 16 of them. A row of
  // exact zeros has no rounding at all.
  constexpr double kEps = std::numeric_limits<double>::epsilon(),
                   kTiny = 16.0 * std::numeric_limits<double>::denorm_min();
  for (std::int64_t i = 0; i < n; ++i)
    if (dirichlet[i]) x[i] = values[i];
  std::vector<double> lv, mag;
  solver.apply_split(x, lv, mag);  // each rank its slab's rows
  std::vector<double> r(static_cast<std::size_t>(n), 0.0), source(static_cast<std::size_t>(n), 0.0);
  for (std::int64_t i = 0; i < n; ++i)
    if (!dirichlet[i]) {
      r[i] = mag[i] > 0.0 ? std::abs(lv[i]) + 16.0 * kEps * mag[i] + kTiny : 0.0;
      source[i] = 2.0 * r[i];
    }
  MultigridReport report;
  std::vector<double> g = solver.solve_source(source, tolerance, report);
  out.iterations = report.iterations;
  for (std::int64_t i = 0; i < n; ++i) g[i] = dirichlet[i] ? 0.0 : std::max(g[i], 0.0);
  // A g's lower bound at node i, and the repair: raise g_i until A g >= 2 r_i (its neighbours' rows then fall by
  // w_ij times the rise; those that fall short of r are visited in turn).
  auto lower = [&](std::int64_t i, double& diag) {
    double m = 0.0;
    const double a = solver.apply_row(g, i, m, diag);
    return m > 0.0 ? a - 16.0 * kEps * m - kTiny : 0.0;
  };
  // A g's lower bound at every node, kept up to date through the repair (one pass over the grid, then the rows
  // the repair touches).
  std::vector<double> low;
  solver.apply_split(g, low, mag);
  for (std::int64_t i = 0; i < n; ++i)
    if (!dirichlet[i]) low[i] = mag[i] > 0.0 ? low[i] - 16.0 * kEps * mag[i] - kTiny : 0.0;
  std::vector<std::int64_t> work;
  std::vector<std::uint8_t> queued(static_cast<std::size_t>(n), 0);
  for (std::int64_t i = 0; i < n; ++i)
    if (!dirichlet[i] && low[i] < r[i]) {
      work.push_back(i);
      queued[i] = 1;
    }
  // A g that must be raised over a whole region (its values below what double precision holds, a deep maze) has
  // no certificate: the budget ends the search after a few passes' worth of rows.
  const std::int64_t budget = std::min<std::int64_t>(50 * static_cast<std::int64_t>(work.size()), 4 * n) + 100000;
  std::int64_t visits = 0;
  std::int64_t nb[6];
  while (!work.empty()) {
    if (++visits > budget) return false;
    const std::int64_t i = work.back();
    work.pop_back();
    queued[i] = 0;
    double diag = 0.0;
    const double a = lower(i, diag);
    low[i] = a;
    if (a >= r[i]) continue;
    if (!(diag > 0.0)) return false;
    g[i] += (2.0 * r[i] - a) / diag * (1.0 + 64.0 * kEps) + kTiny;
    ++out.repaired;
    low[i] = lower(i, diag);
    if (low[i] < r[i]) {  // rounding at a value far above its residual: raise once more
      g[i] += (2.0 * r[i] - low[i]) / diag + std::abs(g[i]) * 64.0 * kEps;
      low[i] = lower(i, diag);
      if (low[i] < r[i]) return false;
    }
    const int count = solver.neighbours(i, nb);
    for (int q = 0; q < count; ++q) {
      const std::int64_t j = nb[q];
      if (dirichlet[j]) continue;
      double dj = 0.0;
      low[j] = lower(j, dj);
      if (!queued[j] && low[j] < r[j]) {
        work.push_back(j);
        queued[j] = 1;
      }
    }
  }
  double c = 0.0;
  for (std::int64_t i = 0; i < n; ++i) {
    if (dirichlet[i]) continue;
    const double a = low[i];
    if (r[i] == 0.0 ? !(a >= 0.0) : !(a > 0.0)) return false;
    if (r[i] > 0.0) c = std::max(c, r[i] / a);
  }
  if (!std::isfinite(c)) return false;
  // c and c g rounded up: c (A g)_i >= |r_i| must hold for the numbers as stored, not only as computed.
  c *= 1.0 + 8.0 * kEps;
  out.scale = c;
  out.bound.assign(static_cast<std::size_t>(n), 0.0);
  for (std::int64_t i = 0; i < n; ++i) out.bound[i] = c * g[i] * (1.0 + 2.0 * kEps);
  return true;
}

std::vector<std::uint8_t> certified_nodes(const MultigridSolver& solver, const std::vector<double>& x,
                                          const std::vector<double>& bound, double accuracy) {
  const std::vector<std::uint8_t>& dirichlet = solver.dirichlet();
  const Grid& g = solver.grid();
  const std::int64_t n = static_cast<std::int64_t>(x.size());
  std::vector<std::uint8_t> ok(static_cast<std::size_t>(n), 0);
  const auto stride = strides(g);
  const Slabs& slabs = solver.slabs();
  // Each rank its own slab's nodes (the loops keep each node's position), then the all-gather.
  for (std::int64_t i0 = slabs.lo[slabs.rank]; i0 < slabs.hi[slabs.rank]; ++i0)
    for (std::int64_t i1 = 0; i1 < g.shape[1]; ++i1) {
      std::int64_t i = i0 * stride[0] + i1 * stride[1];
      for (std::int64_t i2 = 0; i2 < g.shape[2]; ++i2, ++i) {
        if (dirichlet[i] || !(x[i] > 0.0) || !(bound[i] <= accuracy * x[i])) continue;
        const Index3 ia{i0, i1, i2};
        for (int k = 0; k < g.dims && !ok[i]; ++k)
          for (int side = 0; side < 2 && !ok[i]; ++side) {
            const bool inside = side == 0 ? ia[k] > 0 : ia[k] + 1 < g.shape[k];
            if (!inside) continue;
            const std::int64_t j = side == 0 ? i - stride[k] : i + stride[k];
            if (x[j] - x[i] >= 2.0 * (bound[i] + bound[j])) ok[i] = 1;
          }
      }
    }
  gather_slabs(ok, slabs, stride[0]);
  return ok;
}

// The certificate at how.certificate_tolerance, and once more at 1e-6 where that one fails (a rougher g needs
// more repair than the budget allows); its CG iterations counted in res. None where no free node lies below the
// floor (safety x tolerance of the largest Dirichlet value): the floor leaves no remainder, and a certificate
// could only add one. Unless how.certify_always, none either where the floor's remainder is one the direct solve
// takes (DeepSolve::direct_limit_for its bounding box): that costs less than the certificate's solve.
bool certify_twice(const Grid& grid, MultigridSolver& solver, const std::vector<double>& values,
                   std::vector<double>& x, const DeepSolve& how, Certificate& cert, PlanResult& res) {
  const std::vector<std::uint8_t>& dirichlet = solver.dirichlet();
  double scale = 0.0;
  for (std::size_t i = 0; i < values.size(); ++i)
    if (dirichlet[i]) scale = std::max(scale, values[i]);
  const double floor = how.safety * how.multigrid_tolerance * scale;
  std::vector<std::uint8_t> below(x.size(), 0);
  std::int64_t count = 0;
  for (std::size_t i = 0; i < x.size(); ++i)
    if (!dirichlet[i] && !(x[i] >= floor)) {
      below[i] = 1;
      ++count;
    }
  if (count == 0) return false;
  if (!how.certify_always) {
    const Box b = deep_box(grid, below);
    std::int64_t box_nodes = 1;
    for (int k = 0; k < 3; ++k) box_nodes *= b.hi[k] - b.lo[k] + 1;
    if (count <= how.direct_limit_for(grid.dims, box_nodes)) return false;
  }
  bool ok = certify(solver, values, x, how.certificate_tolerance, cert);
  res.solver.iterations += cert.iterations;
  res.solver.certificate_iterations += cert.iterations;
  if (!ok && how.certificate_tolerance > 1e-6) {
    cert = Certificate{};
    ok = certify(solver, values, x, 1e-6, cert);
    res.solver.iterations += cert.iterations;
    res.solver.certificate_iterations += cert.iterations;
  }
  return ok;
}

// W on a region is fixed by its boundary values alone, so the peeled solves are the same discrete solution.
// Level 0 (the global solve) resolves W >= 1e-200 (the goal holds W = 1); each further level solves the
// unresolved nodes with the resolved values around them as boundary data, rescaled to O(1) by the largest
// exponent among them.
void resolve_deep_regions(const Grid& g, const std::vector<std::uint8_t>& kind, bool open, std::vector<XFloat>& w,
                          PlanResult& res, const std::vector<double>& conductivity, const DeepSolve& how,
                          const std::vector<std::uint8_t>* given) {
  const std::int64_t n = g.size();
  // The level counts describe this solve: when plan() iterates (eq. 3, drift) the final field's, each iterate's
  // replacing the last one's, so that deep_multigrid_levels is always a part of levels. CG iterations add up.
  res.solver.levels = 1;
  res.solver.deep_unknowns = 0;
  res.solver.deep_multigrid_levels = 0;
  const double direct_floor = std::log(1e-200), ln2 = std::log(2.0);
  const double mg_floor = how.multigrid_tolerance > 0.0 ? std::log(how.safety * how.multigrid_tolerance) : 0.0;
  const double log_floor = how.multigrid_tolerance > 0.0 ? mg_floor : direct_floor;
  const auto stride = strides(g);
  std::vector<std::uint8_t> deep(n, 0);
  std::int64_t count = 0;
  const XFloat floor_value = XFloat::from_double(std::exp(log_floor));  // W below it: no logarithm per node
  for (std::int64_t i = 0; i < n; ++i)
    if (kind[i] == kFree && (given ? (*given)[i] != 0 : (w[i].m == 0.0 || w[i].less_than(floor_value)))) {
      deep[i] = 1;
      ++count;
    }
  for (int level = 1; count > 0 && level < 4096; ++level) {
    std::vector<double> values(n, 0.0);
    std::int64_t emax = std::numeric_limits<std::int64_t>::min();
    // The ring: resolved nodes next to a deep one (found from the deep nodes, which are usually few).
    std::vector<std::int64_t> ring;
    std::vector<std::uint8_t> in_ring(n, 0);
    for (std::int64_t i = 0; i < n; ++i) {
      if (!deep[i]) continue;
      const Index3 a = g.unravel(i);
      for (int k = 0; k < g.dims; ++k)
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          const std::int64_t c = a[k] + sgn;
          if (c < 0 || c >= g.shape[k]) continue;
          const std::int64_t j = i + sgn * stride[k];
          if (deep[j] || in_ring[j] || w[j].m == 0.0) continue;
          in_ring[j] = 1;
          ring.push_back(j);
          emax = std::max(emax, w[j].e);
        }
    }
    if (ring.empty()) return;
    for (auto i : ring) values[i] = w[i].relative(emax);
    std::vector<std::uint8_t> dirichlet(n);
    for (std::int64_t i = 0; i < n; ++i) dirichlet[i] = !deep[i];
    // The remainder by multigrid again while it is large (each level gains the solver's tolerance in orders
    // of magnitude); by the direct extended-range solve once it is small enough (it gains 200 orders).
    // On the deep nodes' bounding box (grown by the ring): the rest of the grid is Dirichlet and holds no unknown,
    // so a sub-grid solves the same problem for the cost of the box (a replan's remainders are often a few
    // shadows).
    const SubGrid box(g, deep_box(g, deep));
    const bool by_multigrid = how.multigrid_tolerance > 0.0 && count > how.direct_limit_for(g.dims, box.grid.size());
    const std::vector<std::uint8_t> box_dirichlet = box.take(dirichlet);
    const std::vector<double> box_values = box.take(values), box_conductivity = box.take_conductivity(conductivity);
    std::vector<XFloat> x;
    std::vector<std::uint8_t> certified;  // a multigrid level's certified nodes (empty: its floor decides)
    if (by_multigrid) {
      MultigridSolver sub(box.grid, how.multigrid_tolerance, how.max_iterations);
      sub.set_operator(box_dirichlet, open, box_conductivity);
      MultigridReport report;
      std::vector<double> bv = sub.solve(box_values, report);
      res.solver.iterations += report.iterations;
      Certificate cert;
      if (how.certify && certify_twice(box.grid, sub, box_values, bv, how, cert, res))
        certified = box.put(certified_nodes(sub, bv, cert.bound, how.accuracy), n);
      const std::vector<double> v = box.put(bv, n);
      ++res.solver.deep_multigrid_levels;
      x.resize(n);
      for (std::int64_t i = 0; i < n; ++i) x[i] = XFloat::from_double(deep[i] ? std::max(v[i], 0.0) : 0.0);
    } else {
      HarmonicSolver sub(LaplacianSystem::assemble(box.grid, box_dirichlet, open, box_conductivity));
      x = box.put(sub.solve_extended(box_values), n);
    }
    res.solver.levels = level + 1;
    res.solver.deep_unknowns += count;
    // A multigrid level resolves its solution down to safety x tolerance of the largest ring value (its scale);
    // the direct solve keeps the relative accuracy of every value down to the floor of the extended range.
    double ring_max = 0.0;
    for (auto i : ring) ring_max = std::max(ring_max, values[i]);
    const double level_floor = (by_multigrid ? mg_floor + std::log(ring_max) : direct_floor) +
                               static_cast<double>(emax * XFloat::kShift) * ln2;
    std::int64_t left = 0;
    for (std::int64_t i = 0; i < n; ++i) {
      if (!deep[i]) continue;
      XFloat v = x[i];
      if (v.m != 0.0) v.e += emax;
      w[i] = v;
      if (certified.empty() ? v.m != 0.0 && v.log() >= level_floor : certified[i] != 0) {
        deep[i] = 0;
      } else {
        ++left;
      }
    }
    if (left == count) return;  // no progress: flat_cells reports what is left
    count = left;
  }
}


// Stage 3 of plan(), solve: W = 1 - V with W = 1 on the goal and 0 on the other Dirichlet nodes (eq. (1) rewritten),
// in extended-exponent arithmetic, its deep remainders re-solved, then the problem's own iteration; or eq. (1)
// as printed in double precision (`direct`).
std::vector<XFloat> solve_potential(const PlannerSettings& st, const Problem& problem,
                                    const std::vector<std::uint8_t>& kind, std::vector<double>& cond, PlanResult& res) {
  const Grid& g = st.grid;
  const std::int64_t n = g.size();
  const auto t_assemble = Clock::now();
  std::vector<std::uint8_t> dirichlet(n);
  std::int64_t unknowns = 0;
  for (std::int64_t i = 0; i < n; ++i) {
    dirichlet[i] = kind[i] != kFree;
    unknowns += !dirichlet[i];
  }
  res.nodes.unknowns = unknowns;

  std::vector<XFloat> w(n);
  if (unknowns == 0) {
    for (std::int64_t i = 0; i < n; ++i) w[i] = XFloat::from_double(kind[i] == kGoal ? 1.0 : 0.0);
    res.timings.assemble = seconds_since(t_assemble);
    return w;
  }
  const bool multigrid = chooses_multigrid(st.method, st.formulation, g.dims, unknowns, st.sensed);
  std::vector<double> values(n);
  if (multigrid) {
    if (!(st.tolerance > 0.0 && st.tolerance < 1e-3))
      throw SettingError("tolerance", "must lie in (0, 1e-3) (a relative residual)");
    res.solver.method = SolverMethod::multigrid;
    // MPI's start (once a process, ~0.3 s) is not the solve's: outside its timings.
    const auto t_mpi = Clock::now();
    ensure_mpi();
    const double mpi_seconds = seconds_since(t_mpi);
    MultigridSolver solver(g, st.tolerance, st.max_iterations);
    res.solver.ranks = solver.ranks();
    for (std::int64_t i = 0; i < n; ++i) values[i] = kind[i] == kGoal ? 1.0 : 0.0;
    DeepSolve how = DeepSolve::after_multigrid(g, st.tolerance, st.max_iterations);
    how.certify = st.certify;
    how.certify_always = st.certify_always;
    how.accuracy = st.certified_accuracy;
    how.certificate_tolerance = st.certificate_tolerance;
    if (!(how.accuracy > 0.0 && how.accuracy < 1.0)) throw SettingError("certified_accuracy", "must lie in (0, 1)");
    if (!(how.certificate_tolerance > 0.0 && how.certificate_tolerance < 1.0))
      throw SettingError("certificate_tolerance", "must lie in (0, 1)");
    bool first = true;
    // One multigrid solve (from `initial`), its deep remainders re-solved: eq. (1) rewritten for W = 1 - V.
    auto solve = [&](const std::vector<double>& sigma, const std::vector<double>& initial) {
      const auto t_setup = Clock::now();
      if (first) res.timings.assemble = seconds_since(t_assemble) - mpi_seconds;
      solver.set_operator(dirichlet, problem.zero_flux(), sigma);
      res.timings.factor += seconds_since(t_setup);
      const auto t_solve = Clock::now();
      MultigridReport report;
      std::vector<double> v = solver.solve(values, report, initial);
      res.solver.iterations += report.iterations;
      if (first) res.solver.relative_residual = report.relative_residual;
      first = false;
      // The nodes the certificate does not resolve are the deep remainder (the floor decides without one).
      Certificate cert;
      std::vector<std::uint8_t> deep;
      res.solver.certified = how.certify && certify_twice(g, solver, values, v, how, cert, res);
      if (res.solver.certified) {
        deep = certified_nodes(solver, v, cert.bound, how.accuracy);
        for (std::int64_t i = 0; i < n; ++i) deep[i] = kind[i] == kFree && !deep[i];
      }
      std::vector<XFloat> out(n);
      for (std::int64_t i = 0; i < n; ++i)
        out[i] = XFloat::from_double(kind[i] == kGoal ? 1.0 : (dirichlet[i] ? 0.0 : std::max(v[i], 0.0)));
      // sets the level counts
      resolve_deep_regions(g, kind, problem.zero_flux(), out, res, sigma, how, res.solver.certified ? &deep : nullptr);
      res.timings.triangular += seconds_since(t_solve);
      return out;
    };
    w = solve(cond, {});
    problem.iterate(
        cond,
        [&](const std::vector<double>& sigma, const std::vector<XFloat>& previous) {
          std::vector<double> initial(n);
          for (std::int64_t i = 0; i < n; ++i) initial[i] = previous[i].to_double();
          return solve(sigma, initial);
        },
        w, res);
    return w;
  }
  LaplacianSystem system = LaplacianSystem::assemble(g, dirichlet, problem.zero_flux(), cond);
  res.timings.assemble = seconds_since(t_assemble);
  res.solver.method = SolverMethod::direct;
  const auto t_factor = Clock::now();
  HarmonicSolver solver(std::move(system));
  res.timings.factor = seconds_since(t_factor);
  res.solver.factor_nonzeros = solver.factor().factor_nonzeros();
  res.solver.ordering = ordering_name(solver.factor().ordering());
  const auto t_solve = Clock::now();
  if (st.formulation == Formulation::scaled) {
    for (std::int64_t i = 0; i < n; ++i) values[i] = kind[i] == kGoal ? 1.0 : 0.0;
    w = solver.solve_extended(values);
    resolve_deep_regions(g, kind, problem.zero_flux(), w, res, cond);
    problem.iterate(
        cond,
        [&](const std::vector<double>& sigma, const std::vector<XFloat>&) {
          solver.refactor(sigma);
          std::vector<XFloat> next = solver.solve_extended(values);
          resolve_deep_regions(g, kind, problem.zero_flux(), next, res, sigma);
          return next;
        },
        w, res);
  } else {
    for (std::int64_t i = 0; i < n; ++i) values[i] = kind[i] == kGoal ? 0.0 : 1.0;
    const std::vector<double> v = solver.solve(values);
    for (std::int64_t i = 0; i < n; ++i)
      w[i] = XFloat::from_double(kind[i] == kFree || kind[i] == kGoal ? 1.0 - v[i] : 0.0);
    res.solver.levels = 1;  // eq. (1) as printed: one solve, no deep levels
  }
  res.timings.triangular = seconds_since(t_solve);
  return w;
}


PotentialResolver::PotentialResolver(const PlannerSettings& st, SolverMethod method,
                                     const std::vector<std::uint8_t>& kind, const HarmonicField& initial)
    : grid_(st.grid),
      open_(st.open_boundary),
      tolerance_(st.tolerance),
      max_iterations_(st.max_iterations),
      certify_(st.certify),
      certify_always_(st.certify_always),
      accuracy_(st.certified_accuracy),
      certificate_tolerance_(st.certificate_tolerance),
      static_kind_(kind) {
  const Grid& g = grid_;
  std::vector<std::uint8_t> dirichlet(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) dirichlet[i] = kind[i] != kFree;
  if (method == SolverMethod::multigrid) {
    multigrid_ = std::make_unique<MultigridSolver>(g, tolerance_, max_iterations_);
    multigrid_->set_operator(dirichlet, open_, {});  // the static world's operator: solves change rows
    operator_ = dirichlet;
    previous_.resize(g.size());
    for (std::int64_t i = 0; i < g.size(); ++i) previous_[i] = initial.attraction()[i].to_double();
    return;
  }
  solver_ = std::make_unique<HarmonicSolver>(LaplacianSystem::assemble(g, dirichlet, open_));
  std::vector<double> values(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) values[i] = kind[i] == kGoal ? 1.0 : 0.0;
  base_rhs_ = solver_->system().rhs(values);
}

PotentialResolver::~PotentialResolver() = default;

int PotentialResolver::ranks() const { return multigrid_ ? multigrid_->ranks() : 1; }

int PotentialResolver::analyses() const { return solver_ ? solver_->factor().analyze_count() : 0; }

std::vector<XFloat> PotentialResolver::solve(const std::vector<std::uint8_t>& kind,
                                             const std::vector<std::uint8_t>& moving) {
  const Grid& g = grid_;
  const std::int64_t n = g.size();
  const std::vector<std::uint8_t>& kind_ = static_kind_;
  std::vector<XFloat> w(n);
  for (std::int64_t i = 0; i < n; ++i) w[i] = XFloat::from_double(kind_[i] == kGoal ? 1.0 : 0.0);
  if (multigrid_) {
    std::vector<std::uint8_t> dirichlet(n);
    std::vector<double> values(n, 0.0);
    for (std::int64_t i = 0; i < n; ++i) {
      dirichlet[i] = kind[i] != kFree;
      if (kind[i] == kGoal) values[i] = 1.0;
      if (dirichlet[i]) previous_[i] = values[i];
    }
    // Only the rows that changed since the last operator (the spheres' old and new nodes, and their neighbours).
    Index3 lo{g.shape[0], g.shape[1], g.shape[2]}, hi{-1, -1, -1};
    for (std::int64_t i = 0; i < n; ++i)
      if (dirichlet[i] != operator_[i]) {
        const Index3 a = g.unravel(i);
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], a[k] - 1);
          hi[k] = std::max(hi[k], a[k] + 1);
        }
      }
    // A new hierarchy for the new operator: a set-up costs less than the CG iterations a stale one adds (on the
    // replan sweep of bench/multigrid_scale.py at 65^3: 9.8 iterations a replan with it, 12.8 without).
    multigrid_->update_rows(dirichlet, lo, hi, true);
    operator_ = std::move(dirichlet);
    MultigridReport report;
    std::vector<double> v = multigrid_->solve(values, report, previous_);
    iterations_ += report.iterations;
    for (std::int64_t i = 0; i < n; ++i)
      if (kind[i] == kFree) w[i] = XFloat::from_double(std::max(v[i], 0.0));
    PlanResult scratch;
    DeepSolve how = DeepSolve::after_multigrid(g, tolerance_, max_iterations_);
    how.certify = certify_;
    how.certify_always = certify_always_;
    how.accuracy = accuracy_;
    how.certificate_tolerance = certificate_tolerance_;
    // As plan(): the deep remainder is what the certificate leaves (the floor without one).
    Certificate cert;
    std::vector<std::uint8_t> deep;
    const bool certified = how.certify && certify_twice(g, *multigrid_, values, v, how, cert, scratch);
    if (certified) {
      deep = certified_nodes(*multigrid_, v, cert.bound, how.accuracy);
      for (std::int64_t i = 0; i < n; ++i) deep[i] = kind[i] == kFree && !deep[i];
    }
    previous_ = std::move(v);
    resolve_deep_regions(g, kind, open_, w, scratch, {}, how, certified ? &deep : nullptr);
    iterations_ += scratch.solver.iterations;
  } else {
    const LaplacianSystem& sys = solver_->system();
    std::vector<double> values = sys.matrix.values;
    for (std::int64_t j = 0; j < sys.matrix.n; ++j) {
      const bool mj = moving[sys.node_of_unknown[j]];
      for (std::int64_t k = sys.matrix.colptr[j]; k < sys.matrix.colptr[j + 1]; ++k) {
        const std::int64_t i = sys.matrix.rowind[k];
        if (i == j) {
          if (mj) values[k] = 1.0;
        } else if (mj || moving[sys.node_of_unknown[i]]) {
          values[k] = 0.0;
        }
      }
    }
    solver_->factor().refactor(values);
    std::vector<double> b = base_rhs_;
    for (std::int64_t u = 0; u < sys.matrix.n; ++u)
      if (moving[sys.node_of_unknown[u]]) b[u] = 0.0;
    // CHOLMOD's own triangular solves in double precision: L is an M-matrix and b >= 0, so every term of the
    // substitutions has one sign and W keeps its relative accuracy down to the underflow; what falls below
    // plan()'s level-0 floor (1e-200; a maze of seen walls can be deep) is re-solved as plan() does.
    const std::vector<double> x = solver_->factor().solve(b);
    for (std::int64_t u = 0; u < sys.matrix.n; ++u)
      if (!moving[sys.node_of_unknown[u]]) w[sys.node_of_unknown[u]] = XFloat::from_double(std::max(x[u], 0.0));
    PlanResult scratch;
    resolve_deep_regions(g, kind, open_, w, scratch, {});
  }
  return w;
}

}  // namespace hpfvva
