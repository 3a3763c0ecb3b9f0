// Eq. (2): kinematic paths reach the goal, stay outside obstacles as given, and unreachable goals are said so.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hpfvva/planner/planner.hpp"
#include "hpfvva/planner/replanner.hpp"

using namespace hpfvva;

TEST(Path, AroundADiskToTheGoal) {
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {10, 6, 0}, 0.05);
  st.obstacles = {std::make_shared<SphereShape>(2, Vec3{5.0, 3.05, 0}, 1.2)};
  st.start = {1.0, 3.0, 0};
  st.goal = {9.0, 3.0, 0};
  st.goal_radius = 0.2;
  const PlanResult r = plan(st);
  ASSERT_EQ(r.status, PlanStatus::reached) << r.message;
  EXPECT_EQ(r.nodes.flat_cells, 0);
  EXPECT_GT(r.path.min_clearance, 0.0);
  // Longer than the straight line, shorter than half way around the disk and back.
  EXPECT_GT(r.path.length, 7.8);
  EXPECT_LT(r.path.length, 7.8 + M_PI * 1.2);
  const Vec3 last = r.path.points.back();
  EXPECT_NEAR(std::hypot(last[0] - 9.0, last[1] - 3.0), 0.2, 1e-6);
}

TEST(Path, NeverEntersObstaclesOnRandomScenes) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ux(2.0, 8.0), uy(0.5, 5.5), ur(0.2, 0.8);
  int reached = 0;
  for (int scene = 0; scene < 12; ++scene) {
    PlannerSettings st;
    st.grid = Grid::from_box(2, {0, 0, 0}, {10, 6, 0}, 0.05);
    for (int k = 0; k < 8; ++k) {
      if (k % 2)
        st.obstacles.push_back(std::make_shared<SphereShape>(2, Vec3{ux(rng), uy(rng), 0}, ur(rng)));
      else {
        const double x = ux(rng), y = uy(rng), a = ur(rng), b = ur(rng);
        st.obstacles.push_back(std::make_shared<BoxShape>(2, Vec3{x - a, y - b, 0}, Vec3{x + a, y + b, 0}));
      }
    }
    st.start = {0.7, 3.0, 0};
    st.goal = {9.3, 3.0, 0};
    const PlanResult r = plan(st);
    if (!r.start_connected) {
      EXPECT_EQ(r.status, PlanStatus::not_reached);
      continue;
    }
    EXPECT_EQ(r.status, PlanStatus::reached) << r.message;
    EXPECT_EQ(r.nodes.flat_cells, 0);
    for (const auto& p : r.path.points) ASSERT_GT(signed_distance(st.obstacles, p), 0.0);
    reached += r.status == PlanStatus::reached;
  }
  EXPECT_GE(reached, 6);
}

TEST(Path, UnreachableGoalIsReportedWithoutIntegrating) {
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {6, 6, 0}, 0.1);
  // A closed square ring around the goal.
  st.obstacles = {std::make_shared<BoxShape>(2, Vec3{3, 3, 0}, Vec3{5, 3.3, 0}),
                  std::make_shared<BoxShape>(2, Vec3{3, 4.7, 0}, Vec3{5, 5, 0}),
                  std::make_shared<BoxShape>(2, Vec3{3, 3, 0}, Vec3{3.3, 5, 0}),
                  std::make_shared<BoxShape>(2, Vec3{4.7, 3, 0}, Vec3{5, 5, 0})};
  st.start = {1, 1, 0};
  st.goal = {4, 4, 0};
  const PlanResult r = plan(st);
  EXPECT_FALSE(r.start_connected);
  EXPECT_EQ(r.status, PlanStatus::not_reached);
  EXPECT_NE(r.message.find("not connected"), std::string::npos);
  EXPECT_EQ(r.path.points.size(), 1u);
}

TEST(Path, BadPlacementsThrow) {
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {6, 6, 0}, 0.1);
  st.obstacles = {std::make_shared<SphereShape>(2, Vec3{3, 3, 0}, 1.0)};
  st.start = {3, 3, 0};
  st.goal = {5, 5, 0};
  EXPECT_THROW(plan(st), std::invalid_argument);
  st.start = {1, 1, 0};
  st.goal = {7, 5, 0};
  EXPECT_THROW(plan(st), std::invalid_argument);
}

TEST(Replanner, MatchesAFreshPlanAndKeepsTheAnalysis) {
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {6, 4, 0}, 0.05);
  st.obstacles = {std::make_shared<BoxShape>(2, Vec3{1.0, 0.0, 0}, Vec3{1.3, 2.5, 0})};
  st.start = {0.5, 1.0, 0};
  st.goal = {5.5, 2.0, 0};
  Replanner rp(st);
  for (double cx : {2.5, 3.0, 3.5, 4.0}) {
    const auto field = rp.replan({{cx, 2.1, 0}}, {0.6});
    PlannerSettings fresh = st;
    fresh.obstacles.push_back(std::make_shared<SphereShape>(2, Vec3{cx, 2.1, 0}, 0.6));
    fresh.compute_path = false;
    const PlanResult ref = plan(fresh);
    const auto a = field->log_attraction(), b = ref.field->log_attraction();
    double worst = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      ASSERT_EQ(std::isfinite(a[i]), std::isfinite(b[i])) << i;
      if (std::isfinite(a[i])) worst = std::max(worst, std::abs(a[i] - b[i]));
    }
    EXPECT_LT(worst, 1e-10) << "cx = " << cx;
  }
  EXPECT_EQ(rp.replans(), 4);
  EXPECT_EQ(rp.analyses(), 1);
}

// Issue 15: ties in node-in-shape tests are not decided by rounding. A world mirror-symmetric about x = 3 with a
// goal radius that is an exact multiple of the spacing (the build before this counted 11 goal nodes, lopsided,
// and ln W differed from its mirror by 0.12).
TEST(Planner, MirrorSymmetricWorldGivesAMirrorSymmetricField) {
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {6, 4, 0}, 0.1);
  st.obstacles = {std::make_shared<BoxShape>(2, Vec3{1.0, 0.5, 0}, Vec3{1.5, 3.5, 0}),
                  std::make_shared<BoxShape>(2, Vec3{4.5, 0.5, 0}, Vec3{5.0, 3.5, 0})};
  st.start = {0.5, 2.0, 0.0};
  st.goal = {3.0, 2.0, 0.0};
  st.goal_radius = 0.2;
  const PlanResult r = plan(st);
  EXPECT_EQ(r.nodes.goal_cells, 13);  // the lattice points within two cells of the goal
  const Grid& g = st.grid;
  const auto& kind = r.field->kind();
  const auto logw = r.field->log_attraction();
  double worst = 0.0;
  for (std::int64_t i = 0; i < g.shape[0]; ++i)
    for (std::int64_t j = 0; j < g.shape[1]; ++j) {
      const auto a = g.index(i, j, 0), b = g.index(g.shape[0] - 1 - i, j, 0);
      ASSERT_EQ(kind[a], kind[b]) << i << " " << j;
      if (std::isfinite(logw[a])) worst = std::max(worst, std::abs(logw[a] - logw[b]));
    }
  EXPECT_LT(worst, 1e-10);
}
