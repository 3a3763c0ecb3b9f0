#include "hpfvva/planner/harmonic.hpp"

#include <algorithm>
#include <array>
#include <stdexcept>

namespace hpfvva {

double LaplacianSystem::edge_weight(std::int64_t a, std::int64_t b, int axis) const {
  double w = edge_conductance(conductivity, grid.size(), a, b, axis);
  if (open_boundary) {
    const Index3 ia = grid.unravel(a);
    for (int k = 0; k < grid.dims; ++k)
      if (k != axis && (ia[k] == 0 || ia[k] == grid.shape[k] - 1)) w *= 0.5;
  }
  return w;
}

LaplacianSystem LaplacianSystem::assemble(const Grid& grid, const std::vector<std::uint8_t>& dirichlet,
                                          bool open_boundary, const std::vector<double>& conductivity) {
  LaplacianSystem s;
  s.grid = grid;
  s.open_boundary = open_boundary;
  s.conductivity = conductivity;
  const std::int64_t n = grid.size();
  if (static_cast<std::int64_t>(dirichlet.size()) != n) throw std::invalid_argument("assemble: mask size");
  if (!conductivity_size_ok(conductivity.size(), n, grid.dims))
    throw std::invalid_argument("assemble: conductivity size");
  s.unknown_of_node.assign(n, -1);
  for (std::int64_t i = 0; i < n; ++i)
    if (!dirichlet[i]) {
      s.unknown_of_node[i] = static_cast<std::int64_t>(s.node_of_unknown.size());
      s.node_of_unknown.push_back(i);
    }
  const std::int64_t m = static_cast<std::int64_t>(s.node_of_unknown.size());
  SymmetricCsc& a = s.matrix;
  a.n = m;
  a.colptr.assign(m + 1, 0);
  a.rowind.reserve(m * (grid.dims + 1));
  a.values.reserve(m * (grid.dims + 1));
  std::vector<std::pair<std::int64_t, double>> upper;
  for (std::int64_t u = 0; u < m; ++u) {
    const std::int64_t node = s.node_of_unknown[u];
    double diag = 0.0;
    upper.clear();
    s.for_neighbours(node, [&](std::int64_t nb, int axis) {
      const double w = s.edge_weight(node, nb, axis);
      if (w == 0.0) return;
      diag += w;
      const std::int64_t v = s.unknown_of_node[nb];
      if (v >= 0 && v < u) upper.emplace_back(v, -w);
    });
    std::sort(upper.begin(), upper.end());
    for (const auto& [v, w] : upper) {
      a.rowind.push_back(v);
      a.values.push_back(w);
    }
    a.rowind.push_back(u);
    a.values.push_back(diag);
    a.colptr[u + 1] = static_cast<std::int64_t>(a.rowind.size());
  }
  return s;
}

std::vector<double> LaplacianSystem::rhs(const std::vector<double>& values) const {
  std::vector<double> b(node_of_unknown.size(), 0.0);
  for (std::size_t u = 0; u < node_of_unknown.size(); ++u) {
    const std::int64_t node = node_of_unknown[u];
    double acc = 0.0;
    for_neighbours(node, [&](std::int64_t nb, int axis) {
      if (unknown_of_node[nb] < 0 && values[nb] != 0.0) acc += edge_weight(node, nb, axis) * values[nb];
    });
    b[u] = acc;
  }
  return b;
}

namespace {
void dissect(const LaplacianSystem& s, std::array<std::int64_t, 3> lo, std::array<std::int64_t, 3> hi,
             std::vector<std::int64_t>& out) {
  const Grid& g = s.grid;
  std::int64_t count = 1;
  int axis = 0;
  for (int k = 0; k < 3; ++k) {
    count *= hi[k] - lo[k];
    if (hi[k] - lo[k] > hi[axis] - lo[axis]) axis = k;
  }
  auto emit = [&](const std::array<std::int64_t, 3>& a, const std::array<std::int64_t, 3>& b) {
    for (std::int64_t i = a[0]; i < b[0]; ++i)
      for (std::int64_t j = a[1]; j < b[1]; ++j)
        for (std::int64_t k = a[2]; k < b[2]; ++k) {
          const std::int64_t u = s.unknown_of_node[g.index(i, j, k)];
          if (u >= 0) out.push_back(u);
        }
  };
  if (count <= 64 || hi[axis] - lo[axis] < 3) {
    emit(lo, hi);
    return;
  }
  const std::int64_t mid = (lo[axis] + hi[axis]) / 2;
  auto left_hi = hi, right_lo = lo, sep_lo = lo, sep_hi = hi;
  left_hi[axis] = mid;
  right_lo[axis] = mid + 1;
  sep_lo[axis] = mid;
  sep_hi[axis] = mid + 1;
  dissect(s, lo, left_hi, out);
  dissect(s, right_lo, hi, out);
  emit(sep_lo, sep_hi);
}
}  // namespace

std::vector<std::int64_t> grid_nested_dissection(const LaplacianSystem& system) {
  std::vector<std::int64_t> out;
  out.reserve(system.node_of_unknown.size());
  dissect(system, {0, 0, 0}, system.grid.shape, out);
  return out;
}

HarmonicSolver::HarmonicSolver(LaplacianSystem system) : system_(std::move(system)) {
  if (system_.matrix.n == 0) throw std::invalid_argument("HarmonicSolver: no unknowns");
  factor_ = std::make_unique<CholmodFactor>(system_.matrix, grid_nested_dissection(system_));
}

std::vector<double> HarmonicSolver::solve(const std::vector<double>& values) {
  if (static_cast<std::int64_t>(values.size()) != system_.grid.size())
    throw std::invalid_argument("HarmonicSolver::solve: one value per node expected");
  const std::vector<double> x = factor_->solve(system_.rhs(values));
  std::vector<double> out(values);
  for (std::size_t u = 0; u < x.size(); ++u) out[system_.node_of_unknown[u]] = x[u];
  return out;
}

std::vector<XFloat> HarmonicSolver::solve_extended(const std::vector<double>& values) const {
  if (static_cast<std::int64_t>(values.size()) != system_.grid.size())
    throw std::invalid_argument("HarmonicSolver::solve_extended: one value per node expected");
  for (double v : values)
    if (!(v >= 0.0)) throw std::invalid_argument("HarmonicSolver::solve_extended: Dirichlet values must be >= 0");
  const std::vector<XFloat> x = factor_->solve_extended(system_.rhs(values));
  std::vector<XFloat> out(values.size());
  for (std::size_t i = 0; i < values.size(); ++i) out[i] = XFloat::from_double(values[i]);
  for (std::size_t u = 0; u < x.size(); ++u) out[system_.node_of_unknown[u]] = x[u];
  return out;
}

void HarmonicSolver::refactor(const std::vector<double>& conductivity) {
  system_.conductivity = conductivity;
  LaplacianSystem fresh = LaplacianSystem::assemble(
      system_.grid,
      [&] {
        std::vector<std::uint8_t> d(system_.grid.size(), 1);
        for (std::int64_t node : system_.node_of_unknown) d[node] = 0;
        return d;
      }(),
      system_.open_boundary, conductivity);
  if (fresh.matrix.rowind != system_.matrix.rowind)
    throw std::invalid_argument("HarmonicSolver::refactor: conductivity changes the sparsity pattern");
  system_.matrix.values = fresh.matrix.values;
  factor_->refactor(system_.matrix.values);
}

}  // namespace hpfvva
