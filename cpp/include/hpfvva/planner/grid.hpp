// Uniform node grid over the world box: node i on axis k lies at lower[k] + i * spacing.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

namespace hpfvva {

using Vec3 = std::array<double, 3>;
using Index3 = std::array<std::int64_t, 3>;

struct Grid {
  int dims = 2;  // 2 or 3
  Vec3 lower{0.0, 0.0, 0.0};
  Vec3 upper{1.0, 1.0, 0.0};
  double spacing = 0.1;
  Index3 shape{1, 1, 1};  // nodes per axis; shape[2] == 1 when dims == 2

  // Builds the grid; throws std::invalid_argument when the spacing does not divide an extent.
  static Grid from_box(int dims, const Vec3& lower, const Vec3& upper, double spacing);

  std::int64_t size() const { return shape[0] * shape[1] * shape[2]; }
  // C order over (x, y[, z]): the same layout as a numpy array of shape (nx, ny[, nz]).
  std::int64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const { return (i * shape[1] + j) * shape[2] + k; }
  Index3 unravel(std::int64_t n) const {
    const std::int64_t k = n % shape[2];
    const std::int64_t j = (n / shape[2]) % shape[1];
    return {n / (shape[1] * shape[2]), j, k};
  }
  Vec3 node(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return {lower[0] + i * spacing, lower[1] + j * spacing, dims == 3 ? lower[2] + k * spacing : 0.0};
  }
  Vec3 node(std::int64_t n) const {
    const Index3 a = unravel(n);
    return node(a[0], a[1], a[2]);
  }
  bool on_boundary(std::int64_t n) const;
  // Node-in-shape decisions (obstacle margins, goal and start regions, directional and fitness regions) treat
  // distances within this of the threshold as on it, so that floating-point rounding of node coordinates never
  // decides a tie: a mirror-symmetric world gets a mirror-symmetric node marking.
  double tie() const { return 1e-7 * spacing; }
  bool contains(const Vec3& p, double slack = 0.0) const;
};

// Rough peak memory, in bytes, of planning on a grid of this shape (checked before allocating): with the direct
// solver (the Cholesky factor dominates) or with multigrid.
double estimate_plan_memory(int dims, const Index3& shape, bool multigrid = false);

// Conductivities (eq. 3, 4 and the drift planner): one per node (isotropic), or one per node and axis, axis-major
// (s[axis * nodes + node]). The edge (a, b) along `axis` conducts 2 s_a s_b / (s_a + s_b) (0 where either is 0).
inline bool conductivity_size_ok(std::size_t size, std::int64_t nodes, int dims) {
  return size == 0 || static_cast<std::int64_t>(size) == nodes ||
         static_cast<std::int64_t>(size) == static_cast<std::int64_t>(dims) * nodes;
}
inline double edge_conductance(const std::vector<double>& s, std::int64_t nodes, std::int64_t a, std::int64_t b,
                               int axis) {
  if (s.empty()) return 1.0;
  const std::int64_t off = static_cast<std::int64_t>(s.size()) == nodes ? 0 : axis * nodes;
  const double sa = s[off + a], sb = s[off + b];
  return (sa > 0.0 && sb > 0.0) ? 2.0 * sa * sb / (sa + sb) : 0.0;
}

}  // namespace hpfvva
