// Obstacle geometry: signed distances against closed forms and brute force; conservative node marking.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "hpfvva/planner/geometry.hpp"

using namespace hpfvva;

TEST(Geometry, ClosedFormDistances) {
  const BoxShape box(2, {1, 1, 0}, {3, 2, 0});
  EXPECT_NEAR(box.signed_distance({0, 0, 0}), std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(box.signed_distance({2, 1.5, 0}), -0.5, 1e-15);
  EXPECT_NEAR(box.signed_distance({4, 1.5, 0}), 1.0, 1e-15);
  const SphereShape disk(2, {0, 0, 0}, 1.0);
  EXPECT_NEAR(disk.signed_distance({3, 4, 9}), 4.0, 1e-15);  // z ignored in 2-D
  const SphereShape ball(3, {0, 0, 0}, 1.0);
  EXPECT_NEAR(ball.signed_distance({0, 0, 3}), 2.0, 1e-15);
  const CylinderShape cyl(0, 0, 1.0, 0.0, 2.0);
  EXPECT_NEAR(cyl.signed_distance({3, 0, 1}), 2.0, 1e-15);
  EXPECT_NEAR(cyl.signed_distance({0, 0, 3}), 1.0, 1e-15);
  EXPECT_NEAR(cyl.signed_distance({4, 0, 5}), 3.0 * std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(cyl.signed_distance({0.5, 0, 1}), -0.5, 1e-15);
}

TEST(Geometry, ImageDistanceMatchesBruteForce) {
  std::mt19937 rng(3);
  std::bernoulli_distribution dark(0.03);
  const std::int64_t rows = 37, cols = 53;
  std::vector<std::uint8_t> occ(rows * cols);
  for (auto& o : occ) o = dark(rng);
  const ImageShape img(2, rows, cols, occ, 0.0, 5.3, 0.0, 3.7, 0, 0);
  std::uniform_real_distribution<double> ux(-0.5, 5.8), uy(-0.5, 4.2);
  for (int t = 0; t < 300; ++t) {
    const double x = ux(rng), y = uy(rng);
    double best = 1e300;
    for (std::int64_t r = 0; r < rows; ++r)
      for (std::int64_t c = 0; c < cols; ++c) {
        if (!occ[r * cols + c]) continue;
        const Bounds b = img.cell_bounds(0, r, c);
        best = std::min(
            best, std::hypot(std::max({b.lo[0] - x, 0.0, x - b.hi[0]}), std::max({b.lo[1] - y, 0.0, y - b.hi[1]})));
      }
    ASSERT_NEAR(img.signed_distance({x, y, 0}), best, 1e-12) << x << ", " << y;
  }
}

// A voxel map (several layers) and a 2-D map extruded in 3-D: the distance of every query point equals the
// brute-force minimum over the occupied boxes, inside, outside and beyond the map.
TEST(Geometry, VoxelDistanceMatchesBruteForce) {
  std::mt19937 rng(11);
  std::bernoulli_distribution dark(0.02);
  const std::int64_t layers = 9, rows = 13, cols = 17;
  std::vector<std::uint8_t> occ(layers * rows * cols);
  for (auto& o : occ) o = dark(rng);
  const ImageShape vox(3, layers, rows, cols, occ, -1.0, 2.4, 0.5, 3.1, 0.0, 1.8);
  const ImageShape flat(3, 1, rows, cols, std::vector<std::uint8_t>(occ.begin(), occ.begin() + rows * cols), -1.0, 2.4,
                        0.5, 3.1, 0.2, 0.9);
  EXPECT_EQ(vox.kind(), "voxels");
  std::uniform_real_distribution<double> ux(-2.0, 3.4), uy(-0.5, 4.1), uz(-1.0, 2.8);
  for (const ImageShape* s : {&vox, &flat}) {
    for (int t = 0; t < 300; ++t) {
      const Vec3 p{ux(rng), uy(rng), uz(rng)};
      double best = 1e300;
      for (std::int64_t l = 0; l < s->layers_; ++l)
        for (std::int64_t r = 0; r < rows; ++r)
          for (std::int64_t c = 0; c < cols; ++c) {
            if (!s->occupied(l, r, c)) continue;
            const Bounds b = s->cell_bounds(l, r, c);
            double d2 = 0.0;
            for (int k = 0; k < 3; ++k) {
              const double e = std::max({b.lo[k] - p[k], 0.0, p[k] - b.hi[k]});
              d2 += e * e;
            }
            best = std::min(best, std::sqrt(d2));
          }
      ASSERT_NEAR(s->signed_distance(p), best, 1e-12) << p[0] << ", " << p[1] << ", " << p[2];
    }
  }
  EXPECT_THROW(ImageShape(2, 2, 1, 1, {0, 0}, 0, 1, 0, 1, 0, 1), std::invalid_argument);  // layers need 3-D
}

// A map turned by a ROS origin yaw: every distance equals the brute-force distance to the occupied cells turned
// about the origin, each a convex quadrilateral whose corners are turned here (its edges' distances, zero inside),
// and the nodes marked are exactly those nearer than the margin.
TEST(Geometry, TurnedMapDistanceMatchesBruteForceOnTurnedCells) {
  std::mt19937 rng(23);
  std::bernoulli_distribution dark(0.05);
  const std::int64_t rows = 19, cols = 27;
  std::vector<std::uint8_t> occ(rows * cols);
  for (auto& o : occ) o = dark(rng);
  const double x0 = 1.3, y0 = -0.4, h = 0.1, yaw = 0.7;
  const ImageShape img(2, rows, cols, occ, x0, x0 + cols * h, y0, y0 + rows * h, 0, 0, yaw);
  auto turn = [&](double u, double v) {  // a map-frame point, about (x0, y0)
    return std::array<double, 2>{x0 + std::cos(yaw) * (u - x0) - std::sin(yaw) * (v - y0),
                                 y0 + std::sin(yaw) * (u - x0) + std::cos(yaw) * (v - y0)};
  };
  auto brute = [&](double x, double y) {
    double best = 1e300;
    for (std::int64_t r = 0; r < rows; ++r)
      for (std::int64_t c = 0; c < cols; ++c) {
        if (!occ[r * cols + c]) continue;
        const double u0 = x0 + c * h, v0 = y0 + (rows - 1 - r) * h;
        const std::array<std::array<double, 2>, 4> q{turn(u0, v0), turn(u0 + h, v0), turn(u0 + h, v0 + h),
                                                     turn(u0, v0 + h)};
        bool inside = true;
        double d = 1e300;
        for (int k = 0; k < 4; ++k) {
          const auto& a = q[k];
          const auto& b = q[(k + 1) % 4];
          const double ex = b[0] - a[0], ey = b[1] - a[1], px = x - a[0], py = y - a[1];
          inside = inside && ex * py - ey * px >= 0.0;  // counterclockwise corners
          const double t = std::clamp((px * ex + py * ey) / (ex * ex + ey * ey), 0.0, 1.0);
          d = std::min(d, std::hypot(px - t * ex, py - t * ey));
        }
        best = std::min(best, inside ? 0.0 : d);
      }
    return best;
  };
  std::uniform_real_distribution<double> ux(-1.0, 4.5), uy(-1.0, 3.5);
  for (int t = 0; t < 300; ++t) {
    const double x = ux(rng), y = uy(rng);
    ASSERT_NEAR(img.signed_distance({x, y, 0}), brute(x, y), 1e-12) << x << ", " << y;
  }
  const Grid g = Grid::from_box(2, {-1.0, -1.0, 0}, {4.5, 3.5, 0}, 0.05);
  const double margin = 0.5 * 0.05 * std::sqrt(2.0);
  const auto mask = mark_nodes(g, {std::make_shared<ImageShape>(img)}, margin);
  std::int64_t marked = 0;
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 p = g.node(i);
    const double d = brute(p[0], p[1]);
    if (std::abs(d - margin) > 1e-9) EXPECT_EQ(mask[i] != 0, d < margin) << i;
    marked += mask[i];
  }
  EXPECT_GT(marked, 100);
  const Bounds b = img.bounds();  // the box around the turned map's corners
  EXPECT_NEAR(b.lo[0], turn(x0, y0 + rows * h)[0], 1e-12);
  EXPECT_NEAR(b.hi[0], turn(x0 + cols * h, y0)[0], 1e-12);
  EXPECT_NEAR(b.lo[1], y0, 1e-12);
  EXPECT_NEAR(b.hi[1], turn(x0 + cols * h, y0 + rows * h)[1], 1e-12);
  EXPECT_THROW(ImageShape(3, 2, 1, 1, {0, 0}, 0, 1, 0, 1, 0, 1, 0.5), std::invalid_argument);  // voxels: no yaw
}

// A quarter turn is exact: the map turned by pi/2 is the axis-aligned map of its array turned (numpy's rot90).
TEST(Geometry, QuarterTurnedMapIsItsTurnedArray) {
  std::mt19937 rng(29);
  std::bernoulli_distribution dark(0.08);
  const std::int64_t rows = 11, cols = 16;
  std::vector<std::uint8_t> occ(rows * cols), turned(rows * cols);
  for (auto& o : occ) o = dark(rng);
  for (std::int64_t r = 0; r < rows; ++r)
    for (std::int64_t c = 0; c < cols; ++c) turned[(cols - 1 - c) * rows + r] = occ[r * cols + c];
  const double x0 = 0.5, y0 = 0.25, h = 0.2;
  const ImageShape img(2, rows, cols, occ, x0, x0 + cols * h, y0, y0 + rows * h, 0, 0, M_PI / 2);
  const ImageShape axis(2, cols, rows, turned, x0 - rows * h, x0, y0, y0 + cols * h, 0, 0);
  std::uniform_real_distribution<double> ux(-2.5, 1.5), uy(-0.5, 4.0);
  for (int t = 0; t < 300; ++t) {
    const Vec3 p{ux(rng), uy(rng), 0};
    ASSERT_NEAR(img.signed_distance(p), axis.signed_distance(p), 1e-12) << p[0] << ", " << p[1];
  }
}

TEST(Geometry, NodeMarkingIsConservative) {
  const Grid g = Grid::from_box(2, {0, 0, 0}, {4, 4, 0}, 0.1);
  ShapeList shapes{std::make_shared<SphereShape>(2, Vec3{2.03, 1.97, 0}, 0.61),
                   std::make_shared<BoxShape>(2, Vec3{0.52, 2.71, 0}, Vec3{1.33, 3.14, 0})};
  const double margin = 0.5 * 0.1 * std::sqrt(2.0);
  const auto mask = mark_nodes(g, shapes, margin);
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const double d = signed_distance(shapes, g.node(i));
    EXPECT_EQ(mask[i] != 0, d < margin - g.tie()) << i;  // a node on the margin (to 1e-7 of a cell) is free
  }
  // Every cell whose four nodes are free lies outside the geometry: sample points inside such cells.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (std::int64_t i = 0; i + 1 < g.shape[0]; ++i)
    for (std::int64_t j = 0; j + 1 < g.shape[1]; ++j) {
      if (mask[g.index(i, j, 0)] || mask[g.index(i + 1, j, 0)] || mask[g.index(i, j + 1, 0)] ||
          mask[g.index(i + 1, j + 1, 0)])
        continue;
      for (int t = 0; t < 4; ++t) {
        const Vec3 p = {g.lower[0] + (i + u(rng)) * 0.1, g.lower[1] + (j + u(rng)) * 0.1, 0};
        ASSERT_GT(signed_distance(shapes, p), 0.0);
      }
    }
}

namespace {
// mark_nodes on each slab [first, last) of the first axis: the whole grid's mask there and 0 outside.
void expect_slabs_of_the_whole_mask(const Grid& g, const ShapeList& shapes, double margin,
                                    const std::vector<std::pair<std::int64_t, std::int64_t>>& slabs) {
  const auto whole = mark_nodes(g, shapes, margin);
  std::int64_t marked = 0;
  for (auto m : whole) marked += m;
  ASSERT_GT(marked, 0);
  for (const auto& [first, last] : slabs) {
    const auto part = mark_nodes(g, shapes, margin, first, last);
    for (std::int64_t i = 0; i < g.size(); ++i) {
      const std::int64_t i0 = g.unravel(i)[0];
      ASSERT_EQ(part[i], i0 >= first && i0 < last ? whole[i] : 0) << g.dims << "-D node " << i;
    }
  }
}
}  // namespace

TEST(Geometry, SlabMarkingIsTheWholeMasksSlab) {
  // A rank's slab of first-axis indices [first, last): analytic shapes and image cells (turned by a yaw) that
  // cross the slabs' edges, in 2-D; a voxel map (layers of cells, as an OctoMap's leaves become) and a sphere in
  // 3-D.
  std::mt19937 rng(11);
  std::bernoulli_distribution dark(0.1);
  const std::int64_t rows = 9, cols = 13;
  std::vector<std::uint8_t> occ(rows * cols);
  for (auto& o : occ) o = dark(rng);
  expect_slabs_of_the_whole_mask(
      Grid::from_box(2, {0, 0, 0}, {4, 4, 0}, 0.1),
      {std::make_shared<SphereShape>(2, Vec3{2.03, 1.97, 0}, 0.61),
       std::make_shared<BoxShape>(2, Vec3{0.52, 2.71, 0}, Vec3{1.33, 3.14, 0}),
       std::make_shared<ImageShape>(2, rows, cols, occ, 1.1, 1.1 + cols * 0.17, 0.4, 0.4 + rows * 0.17, 0, 0, 0.4)},
      0.5 * 0.1 * std::sqrt(2.0), {{0, 20}, {20, 41}, {13, 27}});
  const std::int64_t layers = 5, r3 = 7, c3 = 8;
  std::vector<std::uint8_t> vox(layers * r3 * c3);
  for (auto& o : vox) o = dark(rng);
  expect_slabs_of_the_whole_mask(Grid::from_box(3, {0, 0, 0}, {2, 2, 1.5}, 0.1),
                                 {std::make_shared<SphereShape>(3, Vec3{1.02, 0.97, 0.71}, 0.33),
                                  std::make_shared<ImageShape>(3, layers, r3, c3, vox, 0.23, 0.23 + c3 * 0.19, 0.31,
                                                               0.31 + r3 * 0.19, 0.1, 1.3, 0.0)},
                                 0.5 * 0.1 * std::sqrt(3.0), {{0, 10}, {10, 21}, {7, 12}});
}
