// The interpolated reference field: exactness on quadratics, continuity of the gradient across cells.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "hpfvva/planner/field.hpp"

using namespace hpfvva;

namespace {
HarmonicField quadratic_field(int dims, bool open, double (*f)(const Vec3&)) {
  const Grid g = Grid::from_box(dims, {0, 0, 0}, {2, 2, 2}, 0.1);
  std::vector<XFloat> w(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) w[i] = XFloat::from_double(f(g.node(i)));
  return HarmonicField(g, w, std::vector<std::uint8_t>(g.size(), kFree), open);
}
double q2(const Vec3& p) { return 1.0 + 0.3 * p[0] + 0.2 * p[1] * p[1] + 0.1 * p[0] * p[1]; }
double q3(const Vec3& p) { return 2.0 + 0.3 * p[0] * p[2] + 0.2 * p[1] * p[1] - 0.1 * p[2]; }
double absolute(const HarmonicField::Sample& s, double v) { return std::ldexp(v, static_cast<int>(256 * s.exponent)); }
}  // namespace

TEST(Field, CatmullRomReproducesQuadraticsInside) {
  const HarmonicField f = quadratic_field(2, false, q2);
  for (double x : {0.33, 0.71, 1.234, 1.5}) {
    for (double y : {0.27, 0.9, 1.61}) {
      const auto s = f.sample({x, y, 0});
      EXPECT_NEAR(absolute(s, s.value), q2({x, y, 0}), 1e-12);
      EXPECT_NEAR(absolute(s, s.gradient[0]), 0.3 + 0.1 * y, 1e-11);
      EXPECT_NEAR(absolute(s, s.gradient[1]), 0.4 * y + 0.1 * x, 1e-11);
    }
  }
  const HarmonicField f3 = quadratic_field(3, false, q3);
  const auto s = f3.sample({0.77, 1.13, 0.52});
  EXPECT_NEAR(absolute(s, s.value), q3({0.77, 1.13, 0.52}), 1e-12);
  EXPECT_NEAR(absolute(s, s.gradient[2]), 0.3 * 0.77 - 0.1, 1e-11);
}

TEST(Field, GradientIsContinuousAcrossCellFaces) {
  // A rough, positive field: the interpolant's gradient must still be continuous at every face.
  const Grid g = Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 0.1);
  std::vector<XFloat> w(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 p = g.node(i);
    w[i] = XFloat::from_double(1.5 + std::sin(7.0 * p[0] + 3.0 * p[1]) + 0.3 * std::cos(11.0 * p[1]));
  }
  const HarmonicField f(g, w, std::vector<std::uint8_t>(g.size(), kFree), false);
  const double eps = 1e-9;
  double worst = 0.0;
  for (int i = 1; i < 10; ++i)
    for (double y : {0.13, 0.45, 0.77}) {
      const double x = 0.1 * i;
      const auto a = f.sample({x - eps, y, 0}), b = f.sample({x + eps, y, 0});
      for (int k = 0; k < 2; ++k)
        worst = std::max(worst, std::abs(absolute(a, a.gradient[k]) - absolute(b, b.gradient[k])));
      const auto c = f.sample({y, x - eps, 0}), d = f.sample({y, x + eps, 0});
      for (int k = 0; k < 2; ++k)
        worst = std::max(worst, std::abs(absolute(c, c.gradient[k]) - absolute(d, d.gradient[k])));
    }
  EXPECT_LT(worst, 1e-6);
  // ...whereas the second derivative may jump (the interpolant is C1, not C2): a check that the test can fail.
  const auto l = f.sample({0.5 - 1e-4, 0.45, 0}), r = f.sample({0.5 + 1e-4, 0.45, 0});
  const auto m1 = f.sample({0.5 - 2e-4, 0.45, 0}), m2 = f.sample({0.5 + 2e-4, 0.45, 0});
  const double left = (absolute(l, l.gradient[0]) - absolute(m1, m1.gradient[0])) / 1e-4;
  const double right = (absolute(m2, m2.gradient[0]) - absolute(r, r.gradient[0])) / 1e-4;
  EXPECT_GT(std::abs(left - right), 1e-3);
}

TEST(Field, ScaleInvariantDirectionAtTinyMagnitudes) {
  // The same field scaled by 2^-5000 gives the same directions.
  const Grid g = Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 0.1);
  std::vector<XFloat> w(g.size()), tiny(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 p = g.node(i);
    w[i] = XFloat::from_double(1.0 + p[0] * p[0] + 0.5 * p[1]);
    tiny[i] = w[i];
    tiny[i].e -= 20;  // times 2^(-5120)
  }
  const HarmonicField a(g, w, std::vector<std::uint8_t>(g.size(), kFree), false);
  const HarmonicField b(g, tiny, std::vector<std::uint8_t>(g.size(), kFree), false);
  Vec3 da, db;
  ASSERT_TRUE(a.direction({0.42, 0.61, 0}, da));
  ASSERT_TRUE(b.direction({0.42, 0.61, 0}, db));
  EXPECT_NEAR(da[0], db[0], 1e-15);
  EXPECT_NEAR(da[1], db[1], 1e-15);
  EXPECT_LT(b.log_attraction()[5] / std::log(10.0), -1500.0);
}

TEST(Field, OpenBoundaryHasZeroNormalDerivative) {
  const Grid g = Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 0.1);
  std::vector<XFloat> w(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 p = g.node(i);
    w[i] = XFloat::from_double(2.0 + std::cos(M_PI * p[0]) * (1.0 + p[1]));
  }
  const HarmonicField f(g, w, std::vector<std::uint8_t>(g.size(), kFree), true);
  for (double y : {0.15, 0.5, 0.85}) {
    EXPECT_NEAR(f.sample({0.0, y, 0}).gradient[0], 0.0, 1e-12);
    EXPECT_NEAR(f.sample({1.0, y, 0}).gradient[0], 0.0, 1e-12);
  }
}

namespace {
// The goal component by the textbook breadth-first search over the stencil's neighbours, node by node.
std::vector<std::uint8_t> component_by_search(const Grid& g, const std::vector<std::uint8_t>& kind) {
  std::vector<std::uint8_t> seen(g.size(), 0);
  std::vector<std::int64_t> queue;
  for (std::int64_t i = 0; i < g.size(); ++i)
    if (kind[i] == kGoal) seen[i] = 1, queue.push_back(i);
  for (std::size_t q = 0; q < queue.size(); ++q) {
    const Index3 a = g.unravel(queue[q]);
    for (int k = 0; k < g.dims; ++k)
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        Index3 b = a;
        b[k] += sgn;
        if (b[k] < 0 || b[k] >= g.shape[k]) continue;
        const std::int64_t j = g.index(b[0], b[1], b[2]);
        if (!seen[j] && kind[j] == kFree) seen[j] = 1, queue.push_back(j);
      }
  }
  return seen;
}
}  // namespace

// The span fill of goal_component against the search on random worlds: obstacle densities around the
// percolation threshold (many small components, long thin ones), several goal nodes, every other node kind.
TEST(Field, GoalComponentMatchesBreadthFirstSearchOnRandomWorlds) {
  std::uint64_t state = 12345;
  auto uniform = [&] {
    state = state * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<double>(state >> 11) * 0x1p-53;
  };
  int components_checked = 0;
  for (int dims = 2; dims <= 3; ++dims)
    for (double density : {0.2, 0.4, 0.55, 0.7})
      for (int trial = 0; trial < 6; ++trial) {
        const Grid g =
            dims == 2 ? Grid::from_box(2, {0, 0, 0}, {40, 23, 0}, 1.0) : Grid::from_box(3, {0, 0, 0}, {13, 9, 17}, 1.0);
        std::vector<std::uint8_t> kind(g.size());
        for (auto& k : kind) {
          const double u = uniform();
          k = u < density ? kObstacle : u < density + 0.02 ? kExcluded : u < density + 0.03 ? kUnreached : kFree;
        }
        for (int goals = 0; goals < 3; ++goals) kind[static_cast<std::size_t>(uniform() * g.size())] = kGoal;
        const auto expected = component_by_search(g, kind);
        EXPECT_EQ(goal_component(g, kind), expected) << dims << "-D, density " << density << ", trial " << trial;
        components_checked += std::count(expected.begin(), expected.end(), 1) > 3;
      }
  EXPECT_GT(components_checked, 20);  // the worlds are not trivially a goal node alone
}

// XFloat::less_than (the deep search's floor test) orders values as their logarithms do, across exponents and
// with zero below everything.
TEST(Field, ExtendedRealsCompareAsTheirLogarithms) {
  std::vector<XFloat> v{XFloat{}, XFloat::from_double(1e-300), XFloat::from_double(3e-78), XFloat::from_double(1e-7),
                        XFloat::from_double(0.5), XFloat::from_double(1.0), XFloat::from_double(7e80)};
  for (double s : {1e-200, 1e-250}) v.push_back(XFloat::from_double(1e-100).scaled(s));  // below double's range
  for (const auto& a : v)
    for (const auto& b : v) {
      const bool by_log = a.m == 0.0 ? b.m != 0.0 : b.m != 0.0 && a.log() < b.log();
      EXPECT_EQ(a.less_than(b), by_log) << a.m << "*2^(256*" << a.e << ") < " << b.m << "*2^(256*" << b.e << ")";
    }
}
