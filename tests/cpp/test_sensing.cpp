// Local sensing (planner/sensing.hpp): line of sight, range and field of view on the planner's grid, and the
// Replanner planning on what was seen.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "hpfvva/planner/replanner.hpp"
#include "hpfvva/planner/sensing.hpp"

using namespace hpfvva;

namespace {
Grid room() { return Grid::from_box(2, {0, 0, 0}, {10, 6, 0}, 0.1); }
}  // namespace

TEST(Sensing, SeesEverythingWithinRangeInAnEmptyWorld) {
  const Grid g = room();
  KnownMap km(g, std::vector<std::uint8_t>(g.size(), 0));
  SensorSettings s;
  s.range = 1.0;
  const Vec3 p{5.03, 3.02, 0.0};
  const auto added = km.sense(p, {1, 0, 0}, s, 0.5);
  std::int64_t inside = 0;
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 x = g.node(i);
    const bool in = std::hypot(x[0] - p[0], x[1] - p[1]) <= 1.0;
    inside += in;
    EXPECT_EQ(km.state()[i], in ? kSeenFree : kUnseen) << i;
    EXPECT_EQ(km.seen_time()[i], in ? 0.5 : -1.0);
  }
  EXPECT_EQ(added, inside);
  EXPECT_NEAR(static_cast<double>(inside), M_PI * 100.0, 40.0);  // pi r^2 / h^2 nodes
  EXPECT_EQ(km.sense(p, {1, 0, 0}, s, 0.7), 0);                  // the map only grows; nothing new
  EXPECT_DOUBLE_EQ(km.known_fraction(), static_cast<double>(inside) / g.size());
}

TEST(Sensing, AWallHidesWhatLiesBehindIt) {
  const Grid g = room();
  std::vector<std::uint8_t> truth(g.size(), 0);
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 x = g.node(i);
    if (std::abs(x[0] - 6.0) < 0.05 && x[1] > 1.0 && x[1] < 5.0) truth[i] = 1;  // a wall x = 6, 1 < y < 5
  }
  KnownMap km(g, truth);
  SensorSettings s;
  s.range = 3.0;
  km.sense({5.0, 3.0, 0.0}, {0, 0, 0}, s, 0.0);
  const auto at = [&](double x, double y) {
    return km.state()[g.index(std::llround(x / 0.1), std::llround(y / 0.1), 0)];
  };
  EXPECT_EQ(at(6.0, 3.0), kSeenOccupied);  // the wall's face
  EXPECT_EQ(at(5.5, 3.0), kSeenFree);
  EXPECT_EQ(at(7.0, 3.0), kUnseen);  // behind it
  EXPECT_EQ(at(7.5, 2.5), kUnseen);
  EXPECT_EQ(at(4.0, 3.0), kSeenFree);  // behind the vehicle: the field of view is all around
  const std::vector<std::uint8_t> free_unknown = km.blocked(false), closed = km.blocked(true);
  std::int64_t blocked = 0, occupied = 0, unseen = 0;
  for (std::int64_t i = 0; i < g.size(); ++i) {
    blocked += free_unknown[i];
    occupied += km.state()[i] == kSeenOccupied;
    unseen += km.state()[i] == kUnseen;
    EXPECT_EQ(closed[i], km.state()[i] != kSeenFree);
    if (km.state()[i] == kSeenOccupied) EXPECT_EQ(truth[i], 1);  // what is seen occupied is occupied
  }
  EXPECT_EQ(blocked, occupied);
  EXPECT_GT(occupied, 20);
  EXPECT_GT(unseen, 0);
  // The face the vehicle sees has no holes: every wall node of x = 6 within range and line of sight of the
  // face, 1 < y < 5 and within 3 m, is seen occupied, slanted rays included.
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 x = g.node(i);
    if (truth[i] && std::hypot(x[0] - 5.0, x[1] - 3.0) <= 3.0) EXPECT_EQ(km.state()[i], kSeenOccupied) << x[1];
  }
}

TEST(Sensing, FieldOfViewIsCentredOnTheHeading) {
  const Grid g = room();
  KnownMap km(g, std::vector<std::uint8_t>(g.size(), 0));
  SensorSettings s;
  s.range = 2.0;
  s.fov = 90.0;
  const Vec3 p{5.0, 3.0, 0.0};
  km.sense(p, {0, 2, 0}, s, 0.0);  // looking +y (any length)
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 x = g.node(i);
    const double dx = x[0] - p[0], dy = x[1] - p[1], d = std::hypot(dx, dy);
    if (d == 0.0 || d > 2.0) continue;
    const double angle = std::acos(std::clamp(dy / d, -1.0, 1.0)) * 180.0 / M_PI;
    if (angle < 44.0) EXPECT_EQ(km.state()[i], kSeenFree) << dx << " " << dy;
    if (angle > 46.0) EXPECT_EQ(km.state()[i], kUnseen) << dx << " " << dy;
  }
}

TEST(Sensing, ReplannerBlocksWhatWasSeenOnOneSymbolicAnalysis) {
  // The replanned field equals a cold plan of the world whose obstacles are the seen nodes (direct solver:
  // every replan a numeric refactorization on the first symbolic analysis).
  PlannerSettings st;
  st.grid = room();
  st.start = {1.0, 3.0, 0};
  st.goal = {9.0, 3.0, 0};
  st.method = SolverMethod::direct;
  Replanner rp(st);
  std::vector<std::uint8_t> blocked(st.grid.size(), 0);
  std::mt19937 rng(1);
  for (int round = 0; round < 3; ++round) {
    for (std::int64_t i = 0; i < st.grid.size(); ++i) {
      const Vec3 x = st.grid.node(i);
      if (std::abs(x[0] - (4.0 + round)) < 0.05 && x[1] > 0.5 + round && x[1] < 4.5) blocked[i] = 1;
    }
    const auto field = rp.replan({}, {}, blocked);
    for (std::int64_t i = 0; i < st.grid.size(); ++i)
      if (blocked[i]) EXPECT_EQ(field->attraction()[i].m, 0.0);
    EXPECT_EQ(field->count_flat(0.0, true), 0);
  }
  EXPECT_EQ(rp.analyses(), 1);
  EXPECT_EQ(rp.replans(), 3);
}
