#include "hpfvva/planner/grid.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "hpfvva/errors.hpp"

namespace hpfvva {

Grid Grid::from_box(int dims, const Vec3& lower, const Vec3& upper, double spacing) {
  if (dims != 2 && dims != 3) throw SettingError("dims", "must be 2 or 3");
  if (!(spacing > 0.0) || !std::isfinite(spacing)) throw SettingError("spacing", "must be a positive number");
  Grid g;
  g.dims = dims;
  g.lower = lower;
  g.upper = upper;
  g.spacing = spacing;
  const char* names = "xyz";
  for (int k = 0; k < 3; ++k) {
    if (k >= dims) {
      g.shape[k] = 1;
      g.lower[k] = g.upper[k] = 0.0;
      continue;
    }
    const double extent = upper[k] - lower[k];
    if (!(extent > 0.0)) {
      std::ostringstream msg;
      msg << "must exceed lower on axis " << names[k];
      throw SettingError("upper", msg.str());
    }
    const double cells = extent / spacing;
    if (!(cells < 1e9)) {
      std::ostringstream msg;
      msg << "gives " << cells << " cells on axis " << names[k] << ", beyond any grid";
      throw SettingError("spacing", msg.str());
    }
    const double rounded = std::round(cells);
    if (rounded < 2.0 || std::abs(cells - rounded) > 1e-6 * std::max(1.0, rounded)) {
      std::ostringstream msg;
      msg << "must divide the extent of axis " << names[k] << " into a whole number of at least 2 cells (" << extent
          << " / " << spacing << " = " << cells << ")";
      throw SettingError("spacing", msg.str());
    }
    g.shape[k] = static_cast<std::int64_t>(rounded) + 1;
  }
  return g;
}

bool Grid::on_boundary(std::int64_t n) const {
  const Index3 a = unravel(n);
  for (int k = 0; k < dims; ++k)
    if (a[k] == 0 || a[k] == shape[k] - 1) return true;
  return false;
}

bool Grid::contains(const Vec3& p, double slack) const {
  for (int k = 0; k < dims; ++k)
    if (!(p[k] >= lower[k] - slack && p[k] <= upper[k] + slack)) return false;  // a NaN lies outside
  return true;
}

double estimate_plan_memory(int dims, const Index3& shape, bool multigrid) {
  const double n = static_cast<double>(shape[0]) * shape[1] * shape[2];
  // Multigrid: no factor. Peak resident memory was 655-693 MiB at 129^3 and 326 MiB at 1025^2 (about 320 bytes a
  // node: the stencil, PFMG's hierarchy, the CG vectors, W and the node kinds; bench/multigrid_scale.py).
  if (multigrid) return 420.0 * n + 64.0 * 1048576.0;
  // Direct: calibrated on bench/planner_vs_spsolve.py (grid nested dissection, supernodal CHOLMOD): the factor held
  // 2.7 n log2 n entries at 513^2 and 1025^2 and 7.7 n^(4/3) at 65^3; peak resident memory was 851 MiB at
  // 1025^2 and 1495 MiB at 65^3. 12 bytes a factor entry and 500 bytes a node bound both from above.
  const double fill = dims == 2 ? 2.8 * n * std::log2(std::max(n, 2.0)) : 8.0 * std::pow(n, 4.0 / 3.0);
  return 12.0 * fill + 500.0 * n;
}

}  // namespace hpfvva
