// Tensor-product Catmull-Rom interpolation on a node lattice (C1 values, continuous gradient), shared by the
// harmonic field and the spatial wind field so that both are interpolated alike.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hpfvva {

// Catmull-Rom weights and their derivatives for the four nodes i0-1 .. i0+2 at offset t in [0, 1].
inline void catmull_rom(double t, double w[4], double dw[4]) {
  const double t2 = t * t, t3 = t2 * t;
  w[0] = 0.5 * (-t3 + 2.0 * t2 - t);
  w[1] = 0.5 * (3.0 * t3 - 5.0 * t2 + 2.0);
  w[2] = 0.5 * (-3.0 * t3 + 4.0 * t2 + t);
  w[3] = 0.5 * (t3 - t2);
  dw[0] = 0.5 * (-3.0 * t2 + 4.0 * t - 1.0);
  dw[1] = 0.5 * (9.0 * t2 - 10.0 * t);
  dw[2] = 0.5 * (-9.0 * t2 + 8.0 * t + 1.0);
  dw[3] = 0.5 * (3.0 * t2 - 2.0 * t);
}

// One axis of the stencil folded onto real nodes: ghost nodes beyond the grid are the linear
// extrapolation (Dirichlet boundary) or the mirror image (zero-flux boundary) of the inner ones.
struct AxisStencil {
  std::int64_t idx[4];
  double w[4], dw[4];
  int count = 0;
  void add(std::int64_t i, double a, double da) {
    for (int q = 0; q < count; ++q)
      if (idx[q] == i) {
        w[q] += a;
        dw[q] += da;
        return;
      }
    idx[count] = i;
    w[count] = a;
    dw[count] = da;
    ++count;
  }
};

inline AxisStencil axis_stencil(double x, double lower, double h, std::int64_t n, bool open) {
  AxisStencil s;
  double u = (x - lower) / h;
  std::int64_t i0 = static_cast<std::int64_t>(std::floor(u));
  i0 = std::clamp<std::int64_t>(i0, 0, n - 2);
  const double t = std::clamp(u - static_cast<double>(i0), 0.0, 1.0);
  double w[4], dw[4];
  catmull_rom(t, w, dw);
  for (int q = 0; q < 4; ++q) {
    const std::int64_t i = i0 - 1 + q;
    const double a = w[q], da = dw[q] / h;
    if (i < 0) {
      if (open) {
        s.add(1, a, da);
      } else {
        s.add(0, 2.0 * a, 2.0 * da);
        s.add(1, -a, -da);
      }
    } else if (i >= n) {
      if (open) {
        s.add(n - 2, a, da);
      } else {
        s.add(n - 1, 2.0 * a, 2.0 * da);
        s.add(n - 2, -a, -da);
      }
    } else {
      s.add(i, a, da);
    }
  }
  return s;
}

}  // namespace hpfvva
