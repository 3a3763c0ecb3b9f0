// The interpolated reference field: exactness on quadratics, continuity of the gradient across cells.
#include <gtest/gtest.h>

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
