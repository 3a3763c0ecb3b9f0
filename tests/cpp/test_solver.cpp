// The harmonic solver against closed forms, the maximum principle, and the extended-range solve.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "boundary_problem.hpp"
#include "hpfvva/planner/planner.hpp"

using namespace hpfvva;

namespace {
// Max error of the discrete solution on nodes strictly between two radii, Dirichlet data from `exact`
// at every node outside (r1, r2) (the closed form extends harmonically there).
template <class F>
double shell_error(int dims, int cells, double r1, double r2, F exact) {
  const double h = 2.0 / cells;
  const Grid g = Grid::from_box(dims, {-1, -1, -1}, {1, 1, 1}, h);
  std::vector<std::uint8_t> d(g.size());
  std::vector<double> values(g.size(), 0.0);
  auto radius = [&](std::int64_t i) {
    const Vec3 p = g.node(i);
    return std::sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
  };
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const double r = radius(i);
    d[i] = (r <= r1 || r >= r2 || g.on_boundary(i));
    if (d[i]) values[i] = exact(std::max(r, 1e-3));
  }
  HarmonicSolver solver(LaplacianSystem::assemble(g, d, false));
  const std::vector<double> v = solver.solve(values);
  double err = 0.0;
  for (std::int64_t i = 0; i < g.size(); ++i)
    if (!d[i]) err = std::max(err, std::abs(v[i] - exact(radius(i))));
  return err;
}
double fitted_slope(const std::vector<double>& x, const std::vector<double>& y) {
  const double n = static_cast<double>(x.size());
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    sx += x[i];
    sy += y[i];
    sxx += x[i] * x[i];
    sxy += x[i] * y[i];
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}
}  // namespace

TEST(Solver, AnnulusSecondOrder) {
  const double r1 = 0.25, r2 = 0.9;
  auto exact = [&](double r) { return std::log(r / r1) / std::log(r2 / r1); };
  // The max-norm error wobbles with how the staircase of Dirichlet nodes meets the circles, so the
  // order is fitted over five refinements by least squares.
  std::vector<double> lh, le;
  for (int cells : {32, 64, 128, 256, 512}) {
    const double e = shell_error(2, cells, r1, r2, exact);
    lh.push_back(std::log(2.0 / cells));
    le.push_back(std::log(e));
    std::printf("annulus cells %d max error %.3e\n", cells, e);
  }
  const double order = fitted_slope(lh, le);
  EXPECT_GT(order, 1.85);
  EXPECT_LT(order, 2.2);
}

TEST(Solver, ConcentricSpheresSecondOrder) {
  const double r1 = 0.3, r2 = 0.95;
  auto exact = [&](double r) { return (1.0 / r1 - 1.0 / r) / (1.0 / r1 - 1.0 / r2); };
  std::vector<double> lh, le;
  for (int cells : {16, 24, 32, 48, 64}) {
    const double e = shell_error(3, cells, r1, r2, exact);
    lh.push_back(std::log(2.0 / cells));
    le.push_back(std::log(e));
    std::printf("spheres cells %d max error %.3e\n", cells, e);
  }
  const double order = fitted_slope(lh, le);
  EXPECT_GT(order, 1.8);
  EXPECT_LT(order, 2.3);
}

TEST(Solver, MaximumPrinciple) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 5.0);
  const Grid g = Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 1.0 / 40);
  std::vector<std::uint8_t> d(g.size(), 0);
  std::vector<double> values(g.size(), 0.0);
  double lo = 1e300, hi = -1e300;
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 p = g.node(i);
    const bool inner = std::hypot(p[0] - 0.4, p[1] - 0.6) < 0.12;
    if (g.on_boundary(i) || inner) {
      d[i] = 1;
      values[i] = u(rng);
      lo = std::min(lo, values[i]);
      hi = std::max(hi, values[i]);
    }
  }
  HarmonicSolver solver(LaplacianSystem::assemble(g, d, false));
  const auto v = solver.solve(values);
  for (std::int64_t i = 0; i < g.size(); ++i)
    if (!d[i]) {
      EXPECT_GT(v[i], lo);
      EXPECT_LT(v[i], hi);
      // Discrete mean-value property: every free node is the average of its neighbours.
      const Index3 a = g.unravel(i);
      const double avg = 0.25 * (v[g.index(a[0] + 1, a[1], 0)] + v[g.index(a[0] - 1, a[1], 0)] +
                                 v[g.index(a[0], a[1] + 1, 0)] + v[g.index(a[0], a[1] - 1, 0)]);
      EXPECT_NEAR(v[i], avg, 1e-12);
    }
}

TEST(Solver, ExtendedSolveMatchesPlainSolve) {
  const Grid g = Grid::from_box(3, {0, 0, 0}, {1, 1, 1}, 1.0 / 20);
  std::vector<std::uint8_t> d(g.size(), 0);
  std::vector<double> values(g.size(), 0.0);
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 p = g.node(i);
    if (g.on_boundary(i)) d[i] = 1;
    if (std::abs(p[0] - 0.8) < 0.06 && std::abs(p[1] - 0.5) < 0.06 && std::abs(p[2] - 0.5) < 0.06) {
      d[i] = 1;
      values[i] = 1.0;
    }
  }
  HarmonicSolver solver(LaplacianSystem::assemble(g, d, false));
  const auto plain = solver.solve(values);
  const auto ext = solver.solve_extended(values);
  for (std::int64_t i = 0; i < g.size(); ++i) {
    if (d[i]) continue;
    ASSERT_GT(plain[i], 0.0);
    EXPECT_NEAR(ext[i].to_double() / plain[i], 1.0, 1e-12);
  }
}

TEST(Solver, RefactorReusesAnalysis) {
  const Grid g = Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 1.0 / 30);
  const auto [d, values] = boundary_x(g);
  LaplacianSystem s = LaplacianSystem::assemble(g, d, false);
  CholmodFactor f(s.matrix);
  const auto b = s.rhs(values);
  const auto x1 = f.solve(b);
  std::vector<double> twice(s.matrix.values);
  for (auto& v : twice) v *= 2.0;
  f.refactor(twice);
  const auto x2 = f.solve(b);
  EXPECT_EQ(f.analyze_count(), 1);
  for (std::size_t i = 0; i < x1.size(); ++i) EXPECT_NEAR(x2[i], 0.5 * x1[i], 1e-13);
  // x is linear in x: the discrete solution reproduces it exactly.
  for (std::size_t u = 0; u < x1.size(); ++u) EXPECT_NEAR(x1[u], g.node(s.node_of_unknown[u])[0], 1e-12);
}

TEST(Solver, DeepCorridorKeepsRelativeAccuracyBeyondDoubleRange) {
  // A corridor one node wide with a dead end: W_k = (r^k - r^(2N+2-k)) / (1 - r^(2N+2)), r = 2 - sqrt 3,
  // down to 10^-1700, far below the double range. The planner must match it entry by entry.
  const int n_free = 3000;
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {n_free + 2.0, 2.0, 0}, 1.0);
  st.goal = {1.0, 1.0, 0.0};
  st.goal_radius = 0.5;
  st.start = {n_free * 1.0, 1.0, 0.0};
  st.margin = 0.0;
  const PlanResult res = plan(st);
  ASSERT_EQ(res.nodes.flat_cells, 0);
  const double r = 2.0 - std::sqrt(3.0);
  const auto logw = res.field->log_attraction();
  double worst = 0.0;
  for (int k = 1; k <= n_free; ++k) {
    const double exact = k * std::log(r) + std::log1p(-std::pow(r, 2.0 * n_free + 2.0 - 2.0 * k)) -
                         std::log1p(-std::pow(r, 2.0 * n_free + 2.0));
    const double got = logw[st.grid.index(k + 1, 1, 0)];
    worst = std::max(worst, std::abs(got - exact));
  }
  EXPECT_LT(worst, 1e-9);  // relative accuracy of W itself
  EXPECT_LT(logw[st.grid.index(n_free, 1, 0)] / std::log(10.0), -1700.0);
  EXPECT_EQ(res.status, PlanStatus::reached) << res.message;
  EXPECT_NEAR(res.path.length, n_free - 1.0 - 0.5, 1e-3);
  EXPECT_GT(res.solver.levels, 1);  // the deep part needed the peeled solves
}
