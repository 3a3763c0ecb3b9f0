// Stencil assembly: the 5- and 7-point Laplacians, Dirichlet elimination and zero-flux boundaries.
#include <gtest/gtest.h>

#include <map>

#include "hpfvva/planner/harmonic.hpp"

using namespace hpfvva;

namespace {
std::map<std::pair<std::int64_t, std::int64_t>, double> entries(const SymmetricCsc& a) {
  std::map<std::pair<std::int64_t, std::int64_t>, double> out;
  for (std::int64_t j = 0; j < a.n; ++j)
    for (std::int64_t k = a.colptr[j]; k < a.colptr[j + 1]; ++k) out[{a.rowind[k], j}] = a.values[k];
  return out;
}
}  // namespace

TEST(Assembly, FivePointStencilInterior) {
  const Grid g = Grid::from_box(2, {0, 0, 0}, {4, 4, 0}, 1.0);  // 5 x 5 nodes
  std::vector<std::uint8_t> d(g.size(), 0);
  for (std::int64_t i = 0; i < g.size(); ++i) d[i] = g.on_boundary(i);
  const LaplacianSystem s = LaplacianSystem::assemble(g, d, false);
  ASSERT_EQ(s.matrix.n, 9);
  const auto e = entries(s.matrix);
  for (std::int64_t u = 0; u < 9; ++u) EXPECT_DOUBLE_EQ(e.at({u, u}), 4.0);
  // Every stored entry is in the upper triangle with sorted rows; neighbours carry -1.
  int off = 0;
  for (const auto& [ij, v] : e) {
    EXPECT_LE(ij.first, ij.second);
    if (ij.first != ij.second) {
      EXPECT_DOUBLE_EQ(v, -1.0);
      ++off;
    }
  }
  EXPECT_EQ(off, 12);  // edges of a 3 x 3 block
  for (std::int64_t j = 0; j < s.matrix.n; ++j)
    for (std::int64_t k = s.matrix.colptr[j] + 1; k < s.matrix.colptr[j + 1]; ++k)
      EXPECT_LT(s.matrix.rowind[k - 1], s.matrix.rowind[k]);
  // Dirichlet elimination: b_u = sum of boundary neighbour values.
  std::vector<double> values(g.size(), 0.0);
  for (std::int64_t i = 0; i < g.size(); ++i)
    if (d[i]) values[i] = 1.0;
  const auto b = s.rhs(values);
  const std::int64_t centre = s.unknown_of_node[g.index(2, 2, 0)];
  const std::int64_t corner = s.unknown_of_node[g.index(1, 1, 0)];
  const std::int64_t edge = s.unknown_of_node[g.index(1, 2, 0)];
  EXPECT_DOUBLE_EQ(b[centre], 0.0);
  EXPECT_DOUBLE_EQ(b[corner], 2.0);
  EXPECT_DOUBLE_EQ(b[edge], 1.0);
}

TEST(Assembly, SevenPointStencil) {
  const Grid g = Grid::from_box(3, {0, 0, 0}, {4, 4, 4}, 1.0);
  std::vector<std::uint8_t> d(g.size(), 0);
  for (std::int64_t i = 0; i < g.size(); ++i) d[i] = g.on_boundary(i);
  const LaplacianSystem s = LaplacianSystem::assemble(g, d, false);
  ASSERT_EQ(s.matrix.n, 27);
  const auto e = entries(s.matrix);
  for (std::int64_t u = 0; u < 27; ++u) EXPECT_DOUBLE_EQ(e.at({u, u}), 6.0);
  EXPECT_EQ(e.size(), 27u + 54u);  // 3 x 3 x 3 block: 54 edges
}

TEST(Assembly, ZeroFluxBoundaryIsSymmetricMirror) {
  // Open boundary, one Dirichlet node: the stencil equals the mirrored-ghost scheme divided by the
  // control-volume fraction, so every row without a Dirichlet neighbour sums to zero.
  const Grid g = Grid::from_box(2, {0, 0, 0}, {3, 3, 0}, 1.0);
  std::vector<std::uint8_t> d(g.size(), 0);
  d[g.index(0, 0, 0)] = 1;
  const LaplacianSystem s = LaplacianSystem::assemble(g, d, true);
  const auto e = entries(s.matrix);
  std::vector<double> rowsum(s.matrix.n, 0.0);
  for (const auto& [ij, v] : e) {
    rowsum[ij.first] += v;
    if (ij.first != ij.second) rowsum[ij.second] += v;
  }
  for (std::int64_t u = 0; u < s.matrix.n; ++u) {
    const std::int64_t node = s.node_of_unknown[u];
    const Index3 a = g.unravel(node);
    const bool touches_dirichlet = (a[0] + a[1] == 1);
    if (!touches_dirichlet) EXPECT_NEAR(rowsum[u], 0.0, 1e-15) << "node " << node;
  }
  // Edge node (1, 0): interior neighbour weight 1, boundary-edge neighbours weight 1/2; diagonal 2.
  const std::int64_t u = s.unknown_of_node[g.index(1, 0, 0)];
  EXPECT_DOUBLE_EQ(e.at({u, u}), 2.0);
  // Corner node (3, 3): two boundary edges of weight 1/2.
  const std::int64_t c = s.unknown_of_node[g.index(3, 3, 0)];
  EXPECT_DOUBLE_EQ(e.at({c, c}), 1.0);
}

TEST(Assembly, GridRejectsSpacingThatDoesNotDivide) {
  EXPECT_THROW(Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 0.3), std::invalid_argument);
  EXPECT_NO_THROW(Grid::from_box(2, {0, 0, 0}, {1, 1, 0}, 0.25));
  EXPECT_EQ(Grid::from_box(3, {0, 0, 0}, {1, 2, 3}, 0.5).size(), 3 * 5 * 7);
}
