// The boundary-value problems of section II on the node grid: div(sigma grad V) = 0 between Dirichlet
// nodes, second-order finite differences (the 5- and 7-point stencils), solved by sparse Cholesky.
#pragma once
#include <memory>
#include <vector>

#include "hpfvva/planner/cholmod_factor.hpp"
#include "hpfvva/planner/grid.hpp"

namespace hpfvva {

// Graph Laplacian of the grid restricted to the non-Dirichlet nodes. Edge (i, j) has conductance
// 2 s_i s_j / (s_i + s_j) from the per-node conductivity s (1 when empty); with an open (zero-flux)
// outer boundary, edges lying in the boundary carry the weight of their half (quarter) control volume,
// which is the symmetric form of the mirrored ghost node.
struct LaplacianSystem {
  Grid grid;
  bool open_boundary = false;
  std::vector<std::int64_t> unknown_of_node;  // -1 for Dirichlet nodes
  std::vector<std::int64_t> node_of_unknown;
  SymmetricCsc matrix;
  std::vector<double> conductivity;

  static LaplacianSystem assemble(const Grid& grid, const std::vector<std::uint8_t>& dirichlet, bool open_boundary,
                                  const std::vector<double>& conductivity = {});
  double edge_weight(std::int64_t a, std::int64_t b, int axis) const;
  // b = sum over Dirichlet neighbours of w_ij * value_j (values indexed by node).
  std::vector<double> rhs(const std::vector<double>& dirichlet_values) const;
  // Visit the neighbours of node n: f(neighbour, axis).
  template <class F>
  void for_neighbours(std::int64_t n, F&& f) const {
    const Index3 a = grid.unravel(n);
    const std::int64_t stride[3] = {grid.shape[1] * grid.shape[2], grid.shape[2], 1};
    for (int k = 0; k < grid.dims; ++k) {
      if (a[k] > 0) f(n - stride[k], k);
      if (a[k] + 1 < grid.shape[k]) f(n + stride[k], k);
    }
  }
};

// Geometric nested dissection of the grid restricted to the unknowns: recursive bisection of the index
// box across its longest axis, the separating plane ordered after both halves. For stencil graphs it
// gives the fill of METIS at a fraction of the ordering time.
std::vector<std::int64_t> grid_nested_dissection(const LaplacianSystem& system);

// Solves the system once assembled; the factor is kept, so new Dirichlet values on the same node
// partition cost two triangular solves and new conductivities on the same pattern one refactorization.
class HarmonicSolver {
 public:
  explicit HarmonicSolver(LaplacianSystem system);
  const LaplacianSystem& system() const { return system_; }
  // Full-grid solution with the given Dirichlet values (plain double arithmetic).
  std::vector<double> solve(const std::vector<double>& dirichlet_values);
  // Full-grid solution in extended-exponent arithmetic; needs dirichlet_values >= 0.
  std::vector<XFloat> solve_extended(const std::vector<double>& dirichlet_values) const;
  void refactor(const std::vector<double>& conductivity);
  const CholmodFactor& factor() const { return *factor_; }
  CholmodFactor& factor() { return *factor_; }

 private:
  LaplacianSystem system_;
  std::unique_ptr<CholmodFactor> factor_;
};

}  // namespace hpfvva
