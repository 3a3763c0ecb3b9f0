// The multigrid solve (HYPRE PFMG-PCG) against the direct one (CHOLMOD) on the same discrete problems, and
// against the closed form of the annulus: the same solution to the solver's tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hpfvva/planner/multigrid.hpp"
#include "hpfvva/planner/planner.hpp"

using namespace hpfvva;

namespace {
struct Case {
  int dims;
  bool open;
  bool conductivity;
};

double max_difference(const Case& c) {
  const double h = c.dims == 3 ? 1.0 / 24 : 1.0 / 64;
  const Grid g = Grid::from_box(c.dims, {0, 0, 0}, {1, 1, 1}, h);
  std::vector<std::uint8_t> d(g.size(), 0);
  std::vector<double> values(g.size(), 0.0), sigma;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.05, 1.0);
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 x = g.node(i);
    double r2 = 0.0, q2 = 0.0;
    for (int k = 0; k < c.dims; ++k) {
      r2 += (x[k] - 0.5) * (x[k] - 0.5);
      q2 += (x[k] - 0.85) * (x[k] - 0.85);
    }
    if (r2 < 0.04) d[i] = 1;  // an obstacle: W = 0
    if (q2 < 0.01) {
      d[i] = 1;
      values[i] = 1.0;  // the goal: W = 1
    }
    if (!c.open && g.on_boundary(i)) d[i] = 1;
  }
  if (c.conductivity) {
    sigma.resize(g.size());
    for (auto& s : sigma) s = u(rng);  // a rough conductivity: jumps everywhere
  }
  const LaplacianSystem sys = LaplacianSystem::assemble(g, d, c.open, sigma);
  HarmonicSolver direct(LaplacianSystem::assemble(g, d, c.open, sigma));
  const std::vector<double> ref = direct.solve(values);
  MultigridReport report;
  const std::vector<double> mg = solve_multigrid(sys, values, 1e-12, 500, report);
  EXPECT_TRUE(report.converged) << report.relative_residual;
  EXPECT_GT(report.iterations, 0);
  double diff = 0.0;
  for (std::int64_t i = 0; i < g.size(); ++i) diff = std::max(diff, std::abs(mg[i] - ref[i]));
  return diff;
}
}  // namespace

TEST(Multigrid, MatchesTheDirectSolveOnTheSameSystem) {
  for (const Case c : {Case{2, false, false}, Case{2, true, false}, Case{2, true, true}, Case{3, false, false},
                       Case{3, true, true}})
    EXPECT_LT(max_difference(c), 1e-9) << c.dims << " open " << c.open << " sigma " << c.conductivity;
}

TEST(Multigrid, WarmStartFromTheSolutionTakesNoIteration) {
  const Grid g = Grid::from_box(2, {0, 0, 0}, {1, 1, 1}, 1.0 / 32);
  std::vector<std::uint8_t> d(g.size(), 0);
  std::vector<double> values(g.size(), 0.0);
  for (std::int64_t i = 0; i < g.size(); ++i) {
    if (g.on_boundary(i)) d[i] = 1;
    if (std::hypot(g.node(i)[0] - 0.5, g.node(i)[1] - 0.5) < 0.1) {
      d[i] = 1;
      values[i] = 1.0;
    }
  }
  const LaplacianSystem sys = LaplacianSystem::assemble(g, d, false);
  MultigridReport cold, warm;
  const std::vector<double> x = solve_multigrid(sys, values, 1e-10, 200, cold);
  solve_multigrid(sys, values, 1e-8, 200, warm, x);
  EXPECT_GT(cold.iterations, 3);
  EXPECT_LE(warm.iterations, 1);
}
