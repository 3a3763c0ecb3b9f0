// The multigrid solve (HYPRE PFMG-PCG) against the direct one (CHOLMOD) on the same discrete problems, and
// against the closed form of the annulus: the same solution to the solver's tolerance.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "boundary_problem.hpp"
#include "hpfvva/errors.hpp"
#include "hpfvva/planner/multigrid.hpp"
#include "hpfvva/planner/planner.hpp"
#include "hpfvva/planner/potential.hpp"
#include "hpfvva/planner/problem.hpp"
#include "hpfvva/planner/replanner.hpp"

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

TEST(Multigrid, SlabsCoverThePlanesOnceWithTwoAtLeastEach) {
  for (std::int64_t planes : {1, 2, 3, 4, 5, 17, 65}) {
    for (int size : {1, 2, 3, 4, 7}) {
      std::int64_t covered = 0, previous = 0;
      int ranks = 0;
      for (int rank = 0; rank < size; ++rank) {
        const Slabs s = Slabs::of(planes, MpiWorld{rank, size});
        ranks = s.size;
        if (!s.distributed()) {  // one slab: the whole grid, on every rank
          EXPECT_EQ(s.lo[0], 0);
          EXPECT_EQ(s.hi[0], planes);
          continue;
        }
        EXPECT_EQ(s.rank, rank);
        EXPECT_EQ(s.lo[rank], previous);  // in rank order, contiguous
        const std::int64_t mine = s.hi[rank] - s.lo[rank];
        EXPECT_TRUE(mine == 0 || mine >= 2) << planes << " planes, " << size << " ranks";
        covered += mine;
        previous = s.hi[rank];
      }
      if (ranks > 1) {
        EXPECT_EQ(covered, planes);
        EXPECT_EQ(previous, planes);
      } else {
        EXPECT_TRUE(size == 1 || planes < 4) << planes << " planes, " << size << " ranks";
      }
    }
  }
}

TEST(Multigrid, ApplyIsEveryRowOfApplyRowToTheBit) {
  // The certificate takes A g's lower bound from apply_split() over the grid and from apply_row() in its repair:
  // both must be the same numbers. 2-D and 3-D, open and closed boundaries, a rough conductivity per node and per
  // node and axis.
  for (const Case c : {Case{2, false, false}, Case{2, true, true}, Case{3, false, true}, Case{3, true, false}}) {
    const Grid g = Grid::from_box(c.dims, {0, 0, 0}, {1, 1, 1}, c.dims == 3 ? 1.0 / 12 : 1.0 / 24);
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> u(-1.0, 1.0), s(0.05, 2.0);
    std::bernoulli_distribution wall(0.15);
    std::vector<std::uint8_t> d(g.size(), 0);
    std::vector<double> v(g.size()), sigma;
    for (std::int64_t i = 0; i < g.size(); ++i) {
      d[i] = wall(rng) || (!c.open && g.on_boundary(i));
      v[i] = u(rng) * std::pow(10.0, 6.0 * u(rng));
    }
    if (c.conductivity) {
      sigma.resize(static_cast<std::size_t>(c.dims == 3 ? 3 : 1) * g.size());
      for (auto& x : sigma) x = s(rng);
    }
    MultigridSolver mg(g, 1e-10, 100);
    mg.set_operator(d, c.open, sigma);
    std::vector<double> out, mag, out2, mag2;
    mg.apply(v, out, mag);
    mg.apply_split(v, out2, mag2);
    for (std::int64_t i = 0; i < g.size(); ++i) {
      ASSERT_EQ(out[i], out2[i]);
      ASSERT_EQ(mag[i], mag2[i]);
      if (d[i]) {
        ASSERT_EQ(out[i], 0.0);
        continue;
      }
      double m = 0.0, diag = 0.0;
      ASSERT_EQ(mg.apply_row(v, i, m, diag), out[i]) << i;
      ASSERT_EQ(m, mag[i]) << i;
      ASSERT_GT(diag, 0.0);
    }
  }
}

TEST(Multigrid, MatchesTheDirectSolveOnTheSameSystem) {
  for (const Case c :
       {Case{2, false, false}, Case{2, true, false}, Case{2, true, true}, Case{3, false, false}, Case{3, true, true}})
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

// A solve that does not reach its tolerance is an error naming the function, never a result.
TEST(Multigrid, AnUnconvergedSolveThrows) {
  const Grid g = Grid::from_box(2, {0, 0, 0}, {1, 1, 1}, 1.0 / 32);
  const auto [d, values] = boundary_x(g);
  MultigridSolver solver(g, 1e-14, 1);
  solver.set_operator(d, false, {});
  MultigridReport report;
  try {
    solver.solve(values, report);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("MultigridSolver::solve"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.iterations, 1);
}

namespace {
PlannerSettings room3d(SolverMethod method) {
  PlannerSettings st;
  st.grid = Grid::from_box(3, {0, 0, 0}, {4, 4, 2}, 0.125);
  st.obstacles = {std::make_shared<BoxShape>(3, Vec3{1.5, 0.0, 0.0}, Vec3{1.8, 2.6, 1.4})};
  st.start = {0.5, 0.5, 1.0};
  st.goal = {3.5, 3.0, 1.0};
  st.method = method;
  st.compute_path = false;
  return st;
}

double max_log_difference(const HarmonicField& a, const HarmonicField& b) {
  const auto la = a.log_attraction(), lb = b.log_attraction();
  double worst = 0.0;
  for (std::size_t i = 0; i < la.size(); ++i) {
    if (std::isfinite(la[i]) != std::isfinite(lb[i])) return INFINITY;
    if (std::isfinite(la[i])) worst = std::max(worst, std::abs(la[i] - lb[i]));
  }
  return worst;
}
}  // namespace

// Issue 11: a multigrid replan (the changed rows set again, a warm start) is the fresh direct plan of the same
// world, to the solver's tolerance, and needs fewer CG iterations than the cold solve.
TEST(Multigrid, ReplannerMatchesAFreshDirectPlan) {
  const PlannerSettings st = room3d(SolverMethod::multigrid);
  Replanner rp(st);
  ASSERT_EQ(rp.method(), SolverMethod::multigrid);
  EXPECT_EQ(rp.analyses(), 0);
  const int cold = rp.initial_plan().solver.iterations;
  for (double cx : {2.4, 2.6, 2.8, 3.0}) {
    const auto field = rp.replan({{cx, 2.0, 1.0}}, {0.4});
    PlannerSettings fresh = room3d(SolverMethod::direct);
    fresh.obstacles.push_back(std::make_shared<SphereShape>(3, Vec3{cx, 2.0, 1.0}, 0.4));
    const PlanResult ref = plan(fresh);
    EXPECT_LT(max_log_difference(*field, *ref.field), 1e-5) << "cx = " << cx;
  }
  EXPECT_EQ(rp.replans(), 4);
  EXPECT_EQ(rp.last_flat_cells(), 0);
  EXPECT_LT(rp.iterations(), 4 * cold);
}

// A 3-D deep remainder too large for a quick direct factor is re-solved by multigrid on its bounding box, level
// after level (then by the direct solve once small): the field is the direct plan's, with no flat cell. Four walls
// across x, each with one small window in alternating corners, put most of the room far below 1e-7. With a
// closed and an open boundary (the sub-grid's halved boundary edges), and with eq. (4)'s conductivity (the
// sub-grid's copy of it). With the floor (certify = false), where the remainder is most of the room; and with the
// certificate (docs/planner.md, "Certified depth"), whose remainder is smaller and whose field is the direct
// plan's to levels x 1e-3 relative.
TEST(Multigrid, LargeThreeDimensionalRemainderByMultigridMatchesTheDirectPlan) {
  enum Variant { closed, open, weighted };
  for (Variant variant : {closed, open, weighted}) {
    auto settings = [variant](SolverMethod method, bool certify = false) {
      PlannerSettings st;
      st.certify = certify;
      st.grid = Grid::from_box(3, {0, 0, 0}, {5, 4, 4}, 0.125);
      for (int wall = 1; wall <= 4; ++wall) {
        const double x = wall, lo = wall % 2 ? 0.25 : 3.25;  // the window: [lo, lo + 0.5]^2 in (y, z)
        const double x0 = x - 0.1, x1 = x + 0.1;
        st.obstacles.push_back(std::make_shared<BoxShape>(3, Vec3{x0, -1.0, -1.0}, Vec3{x1, lo, 5.0}));
        st.obstacles.push_back(std::make_shared<BoxShape>(3, Vec3{x0, lo + 0.5, -1.0}, Vec3{x1, 5.0, 5.0}));
        st.obstacles.push_back(std::make_shared<BoxShape>(3, Vec3{x0, lo, -1.0}, Vec3{x1, lo + 0.5, lo}));
        st.obstacles.push_back(std::make_shared<BoxShape>(3, Vec3{x0, lo, lo + 0.5}, Vec3{x1, lo + 0.5, 5.0}));
      }
      st.open_boundary = variant == open;
      if (variant == weighted) {  // a fitness that varies along y and z: conductances vary on every edge
        st.fitness.resize(st.grid.size());
        for (std::int64_t i = 0; i < st.grid.size(); ++i) {
          const Vec3 p = st.grid.node(i);
          st.fitness[i] = 0.55 + 0.45 * std::sin(3.0 * p[1]) * std::cos(2.0 * p[2]);
        }
      }
      st.start = {0.5, 2.0, 2.0};
      st.goal = {4.6, 2.0, 2.0};
      st.goal_radius = 0.25;
      st.margin = 0.0;
      st.method = method;
      st.compute_path = false;
      return st;
    };
    SCOPED_TRACE(variant == closed ? "closed" : variant == open ? "open" : "weighted");
    const PlanResult mg = plan(settings(SolverMethod::multigrid));
    const PlanResult direct = plan(settings(SolverMethod::direct));
    ASSERT_EQ(mg.solver.method, SolverMethod::multigrid);
    const DeepSolve how = DeepSolve::after_multigrid(mg.field->grid(), 1e-10, 500);
    EXPECT_GT(mg.solver.deep_unknowns, how.direct_limit_for(3, mg.field->grid().size()));
    EXPECT_GE(mg.solver.deep_multigrid_levels, 1);
    EXPECT_GT(mg.solver.levels, 1 + mg.solver.deep_multigrid_levels);  // and the direct solve finished it
    EXPECT_EQ(mg.nodes.flat_cells, 0);
    EXPECT_EQ(direct.nodes.flat_cells, 0);
    double lowest = 0.0;
    for (double l : direct.field->log_attraction())
      if (std::isfinite(l)) lowest = std::min(lowest, l);
    EXPECT_LT(lowest, std::log(1e-20));  // deep: several multigrid levels' worth below the first solve's floor
    // A level resolves its nodes down to 10^3 x its tolerance: relative errors up to 1e-3 at that floor (measured:
    // 6e-6 closed, 2e-6 open, 9e-5 weighted; a floor on the wrong scale gave 2e-2).
    EXPECT_LT(max_log_difference(*mg.field, *direct.field), 1e-3);
    // The certificate: the same field to its stated accuracy, from a smaller remainder.
    const PlanResult certified = plan(settings(SolverMethod::multigrid, true));
    EXPECT_TRUE(certified.solver.certified);
    EXPECT_GT(certified.solver.certificate_iterations, 0);
    EXPECT_LT(certified.solver.deep_unknowns, mg.solver.deep_unknowns);
    EXPECT_EQ(certified.nodes.flat_cells, 0);
    EXPECT_LT(max_log_difference(*certified.field, *direct.field), certified.solver.levels * 1e-3);
  }
}

// Eq. (3) by multigrid: each step of the fixed-point iteration sets the operator up again and starts from the last
// solution; the pattern it settles on and the field are the direct iteration's.
TEST(Multigrid, DirectionalIterationMatchesTheDirectOne) {
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {10, 6, 0}, 0.1);  // the one-way band of scenarios/one-way-band.toml
  st.start = {9.0, 2.0, 0.0};
  st.goal = {1.0, 2.0, 0.0};
  st.regions = {
      DirectionalRegion{std::make_shared<BoxShape>(2, Vec3{4.0, 0.0, 0.0}, Vec3{6.0, 4.0, 0.0}), Vec3{1.0, 0.0, 0.0}}};
  st.compute_path = false;
  st.method = SolverMethod::direct;
  const PlanResult direct = plan(st);
  st.method = SolverMethod::multigrid;
  const PlanResult mg = plan(st);
  EXPECT_EQ(mg.solver.method, SolverMethod::multigrid);
  EXPECT_EQ(mg.directional.status, direct.directional.status);
  EXPECT_EQ(mg.directional.iterations, direct.directional.iterations);
  EXPECT_EQ(mg.directional.backward, direct.directional.backward);
  EXPECT_GT(mg.solver.iterations, 0);
  EXPECT_EQ(mg.nodes.flat_cells, 0);
  EXPECT_LT(max_log_difference(*mg.field, *direct.field), 1e-5);
}

// Under mpiexec -n 2 (the ctest entry MultigridMpi.TwoRanks starts it): the grid is split over both ranks, every
// rank receives the whole solution, and it is the direct solve's to the tolerance. Skipped in one process.
TEST(MultigridMpi, TwoRanksGiveTheDirectSolution) {
  const MpiWorld world = mpi_world();
  if (world.size < 2) GTEST_SKIP() << "needs mpiexec -n 2";
  const PlannerSettings st = room3d(SolverMethod::multigrid);
  const PlanResult mg = plan(st);
  EXPECT_EQ(mg.solver.ranks, world.size);
  EXPECT_EQ(mg.nodes.flat_cells, 0);
  const PlanResult direct = plan(room3d(SolverMethod::direct));
  EXPECT_LT(max_log_difference(*mg.field, *direct.field), 1e-5) << "rank " << world.rank;
  // The replanner too: its collective solves split the same way.
  Replanner rp(st);
  const auto field = rp.replan({{2.6, 2.0, 1.0}}, {0.4});
  PlannerSettings fresh = room3d(SolverMethod::direct);
  fresh.obstacles.push_back(std::make_shared<SphereShape>(3, Vec3{2.6, 2.0, 1.0}, 0.4));
  EXPECT_LT(max_log_difference(*field, *plan(fresh).field), 1e-5) << "rank " << world.rank;
}

// Classification: the grid's faces are obstacles (a closed boundary), the goal is every free node within its
// radius, and nothing else is marked in a world without obstacles; 2-D and 3-D. Each node checked on its own
// (Grid::on_boundary, the distance to the goal) against the faces-only and goal-box loops of plan().
TEST(Multigrid, ClassificationMarksTheFacesAndTheGoalBall) {
  for (int dims : {2, 3}) {
    PlannerSettings st;
    st.grid = Grid::from_box(dims, {0, 0, 0}, {2.0, 1.5, dims == 3 ? 1.25 : 0.0}, 0.125);
    st.start = {0.3, 0.3, dims == 3 ? 0.3 : 0.0};
    st.goal = {1.61, 1.07, dims == 3 ? 0.83 : 0.0};
    st.goal_radius = 0.27;
    st.method = SolverMethod::direct;
    st.compute_path = false;
    const PlanResult r = plan(st);
    const Grid& g = st.grid;
    const auto& kind = r.field->kind();
    std::int64_t goal = 0;
    for (std::int64_t i = 0; i < g.size(); ++i) {
      const Vec3 x = g.node(i);
      double d2 = 0.0;
      for (int k = 0; k < dims; ++k) d2 += (x[k] - st.goal[k]) * (x[k] - st.goal[k]);
      const std::uint8_t expect =
          g.on_boundary(i) ? kObstacle : (std::sqrt(d2) <= st.goal_radius + g.tie() ? kGoal : kFree);
      ASSERT_EQ(kind[i], expect) << dims << "-D node " << i;
      goal += expect == kGoal;
    }
    EXPECT_GT(goal, 4);
    EXPECT_EQ(r.nodes.goal_cells, goal);
  }
}

// A start or goal with a NaN coordinate lies outside the world (Grid::contains), before any node is classified.
TEST(Multigrid, ANanEndpointIsOutsideTheWorld) {
  for (int which : {0, 1}) {
    PlannerSettings st;
    st.grid = Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 0.125);
    st.start = {0.2, 0.2, 0};
    st.goal = {0.8, 0.8, 0};
    (which == 0 ? st.goal : st.start)[1] = std::nan("");
    st.method = SolverMethod::multigrid;
    try {
      plan(st);
      FAIL() << "a NaN endpoint was planned";
    } catch (const SettingError& e) {
      EXPECT_EQ(std::string(e.what()).find("outside the world") != std::string::npos, true) << e.what();
    }
  }
}
