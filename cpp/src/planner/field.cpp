#include "hpfvva/planner/field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hpfvva/numerics/interpolation.hpp"

namespace hpfvva {

std::vector<std::uint8_t> goal_component(const Grid& g, const std::vector<std::uint8_t>& kind) {
  const std::int64_t n = g.size();
  std::vector<std::uint8_t> seen(n, 0);
  // A span fill: the goal and the free nodes are passable, and every goal node is a seed, so this is the
  // breadth-first search's set. Each seed fills its whole run of passable nodes along the last axis (stride 1,
  // the grid's fastest in 2-D and 3-D), then seeds the first node of every passable stretch of the neighbouring
  // runs beside it: a node is visited a constant number of times and never divided into its indices (a replan's
  // search spends its time here: on a replay of the city's replans of bench/sensing.py, its share of the samples
  // fell from 2.8% to 1.4% against the node-by-node search).
  const int run_axis = g.dims - 1;
  const std::int64_t len = g.shape[run_axis];
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  auto passable = [&](std::int64_t j) { return kind[j] == kFree || kind[j] == kGoal; };
  std::vector<std::int64_t> stack;
  for (std::int64_t i = 0; i < n; ++i)
    if (kind[i] == kGoal) stack.push_back(i);
  while (!stack.empty()) {
    const std::int64_t i = stack.back();
    stack.pop_back();
    if (seen[i]) continue;
    const std::int64_t base = i - i % len;  // the run's first node
    std::int64_t lo = i - base, hi = lo;
    while (lo > 0 && passable(base + lo - 1)) --lo;  // an unseen run has no seen passable node beside it
    while (hi + 1 < len && passable(base + hi + 1)) ++hi;
    std::fill(seen.begin() + base + lo, seen.begin() + base + hi + 1, std::uint8_t{1});
    std::int64_t rest = base / len;  // the run's indices along the other axes, the last of them first
    for (int k = run_axis - 1; k >= 0; --k) {
      const std::int64_t ak = rest % g.shape[k];
      rest /= g.shape[k];
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        if (ak + sgn < 0 || ak + sgn >= g.shape[k]) continue;
        const std::int64_t nb = base + sgn * stride[k];
        bool before = false;
        for (std::int64_t c = lo; c <= hi; ++c) {
          const bool open = !seen[nb + c] && passable(nb + c);
          if (open && !before) stack.push_back(nb + c);
          before = open;
        }
      }
    }
  }
  return seen;
}

HarmonicField::HarmonicField(Grid grid, std::vector<XFloat> w, std::vector<std::uint8_t> kind, bool open_boundary)
    : grid_(std::move(grid)), w_(std::move(w)), kind_(std::move(kind)), open_(open_boundary) {
  if (static_cast<std::int64_t>(w_.size()) != grid_.size() || w_.size() != kind_.size())
    throw std::invalid_argument("HarmonicField: one value per node expected");
}

HarmonicField::Sample HarmonicField::sample(const Vec3& p) const {
  AxisStencil ax[3];
  for (int k = 0; k < 3; ++k) {
    if (k < grid_.dims) {
      ax[k] = axis_stencil(p[k], grid_.lower[k], grid_.spacing, grid_.shape[k], open_);
    } else {
      ax[k].add(0, 1.0, 0.0);
    }
  }
  Sample out;
  std::int64_t emax = std::numeric_limits<std::int64_t>::min();
  bool any = false;
  for (int a = 0; a < ax[0].count; ++a)
    for (int b = 0; b < ax[1].count; ++b)
      for (int c = 0; c < ax[2].count; ++c) {
        const XFloat& v = w_[grid_.index(ax[0].idx[a], ax[1].idx[b], ax[2].idx[c])];
        if (v.m != 0.0) {
          emax = std::max(emax, v.e);
          any = true;
        }
      }
  if (!any) return out;
  out.exponent = emax;
  for (int a = 0; a < ax[0].count; ++a)
    for (int b = 0; b < ax[1].count; ++b)
      for (int c = 0; c < ax[2].count; ++c) {
        const double v = w_[grid_.index(ax[0].idx[a], ax[1].idx[b], ax[2].idx[c])].relative(emax);
        if (v == 0.0) continue;
        out.value += ax[0].w[a] * ax[1].w[b] * ax[2].w[c] * v;
        out.gradient[0] += ax[0].dw[a] * ax[1].w[b] * ax[2].w[c] * v;
        out.gradient[1] += ax[0].w[a] * ax[1].dw[b] * ax[2].w[c] * v;
        out.gradient[2] += ax[0].w[a] * ax[1].w[b] * ax[2].dw[c] * v;
      }
  return out;
}

void HarmonicField::set_start_region(const Vec3& center, double radius, const Vec3& exit) {
  has_start_ = true;
  start_center_ = center;
  start_radius_ = radius;
  start_exit_ = exit;
}

bool HarmonicField::direction(const Vec3& p, Vec3& out) const {
  if (has_start_) {
    double d2 = 0.0, e2 = 0.0;
    for (int k = 0; k < grid_.dims; ++k) {
      d2 += (p[k] - start_center_[k]) * (p[k] - start_center_[k]);
      e2 += (start_exit_[k] - p[k]) * (start_exit_[k] - p[k]);
    }
    if (d2 <= start_radius_ * start_radius_ && e2 > 0.0) {
      out = {0.0, 0.0, 0.0};
      for (int k = 0; k < grid_.dims; ++k) out[k] = (start_exit_[k] - p[k]) / std::sqrt(e2);
      return true;
    }
  }
  const Vec3 v = has_conductivity() ? flux(p) : sample(p).gradient;
  double norm = 0.0;
  for (int k = 0; k < grid_.dims; ++k) norm += v[k] * v[k];
  norm = std::sqrt(norm);
  out = {0.0, 0.0, 0.0};
  if (!(norm > 0.0) || !std::isfinite(norm)) return false;
  for (int k = 0; k < grid_.dims; ++k) out[k] = v[k] / norm;
  return true;
}

void HarmonicField::set_conductivity(std::vector<double> conductivity) {
  if (conductivity.empty() || !conductivity_size_ok(conductivity.size(), grid_.size(), grid_.dims))
    throw std::invalid_argument("HarmonicField::set_conductivity: one value per node (or per node and axis) expected");
  sigma_ = std::move(conductivity);
}

Vec3 HarmonicField::flux(const Vec3& p, std::int64_t* exponent) const {
  const int dims = grid_.dims;
  const double h = grid_.spacing;
  const std::int64_t stride[3] = {grid_.shape[1] * grid_.shape[2], grid_.shape[2], 1};
  // For component k: the face lattice index (the face between node i and i + 1 along k, i in -1 .. n_k - 1)
  // and its weight t along k; along the other axes the node lattice's cell and weight.
  struct Corner {
    std::int64_t a = -1;  // node on the low side of the face; -1: a face beyond the grid
    double weight = 0.0;  // negative: a ghost face beyond a zero-flux boundary, the mirror of the first inner one
  };
  Corner corners[3][8];
  int count[3] = {0, 0, 0};
  std::int64_t emax = std::numeric_limits<std::int64_t>::min();
  for (int k = 0; k < dims; ++k) {
    std::int64_t lo[3];
    double t[3];
    for (int m = 0; m < dims; ++m) {
      const double u = (p[m] - grid_.lower[m]) / h - (m == k ? 0.5 : 0.0);
      const std::int64_t first = m == k ? -1 : 0, last = m == k ? grid_.shape[m] - 2 : grid_.shape[m] - 2;
      lo[m] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(u)), first, std::max(first, last));
      t[m] = std::clamp(u - static_cast<double>(lo[m]), 0.0, 1.0);
    }
    for (int c = 0; c < (1 << dims); ++c) {
      double weight = 1.0;
      std::int64_t idx[3] = {0, 0, 0};
      for (int m = 0; m < dims; ++m) {
        const int bit = (c >> m) & 1;
        idx[m] = lo[m] + bit;
        weight *= bit ? t[m] : 1.0 - t[m];
      }
      Corner& corner = corners[k][count[k]++];
      corner.weight = weight;
      if (weight == 0.0) continue;
      if (idx[k] < 0 || idx[k] + 1 >= grid_.shape[k]) {
        // Beyond the grid: with a zero-flux boundary, the mirror image of the first face inside (so that the
        // normal flux vanishes on the boundary itself, where the last node lies); otherwise no flux.
        if (!open_ || grid_.shape[k] < 2) continue;
        idx[k] = idx[k] < 0 ? 0 : grid_.shape[k] - 2;
        corner.weight = -weight;
      }
      bool inside = true;
      for (int m = 0; m < dims; ++m) inside = inside && idx[m] >= 0 && idx[m] < grid_.shape[m];
      if (!inside) continue;
      corner.a = grid_.index(idx[0], idx[1], dims == 3 ? idx[2] : 0);
      for (std::int64_t n : {corner.a, corner.a + stride[k]})
        if (w_[n].m != 0.0) emax = std::max(emax, w_[n].e);
    }
  }
  Vec3 out{0.0, 0.0, 0.0};
  if (emax == std::numeric_limits<std::int64_t>::min()) return out;
  if (exponent) *exponent = emax;
  for (int k = 0; k < dims; ++k)
    for (int c = 0; c < count[k]; ++c) {
      const Corner& corner = corners[k][c];
      if (corner.a < 0) continue;
      const std::int64_t a = corner.a, b = a + stride[k];
      const double conductance = edge_conductance(sigma_, grid_.size(), a, b, k);
      out[k] += corner.weight * conductance * (w_[b].relative(emax) - w_[a].relative(emax)) / h;
    }
  return out;
}

std::vector<double> HarmonicField::potential() const {
  std::vector<double> v(w_.size());
  for (std::size_t i = 0; i < w_.size(); ++i) v[i] = 1.0 - w_[i].to_double();
  return v;
}

std::vector<double> HarmonicField::log_attraction() const {
  std::vector<double> v(w_.size());
  for (std::size_t i = 0; i < w_.size(); ++i)
    v[i] = w_[i].m == 0.0 ? -std::numeric_limits<double>::infinity() : w_[i].log();
  return v;
}

std::int64_t HarmonicField::count_flat(double tolerance, bool relative) const {
  std::int64_t flat = 0;
  const std::int64_t stride[3] = {grid_.shape[1] * grid_.shape[2], grid_.shape[2], 1};
  for (std::int64_t n = 0; n < grid_.size(); ++n) {
    if (kind_[n] != kFree) continue;
    const XFloat& wn = w_[n];
    if (wn.m == 0.0) {
      ++flat;
      continue;
    }
    const Index3 a = grid_.unravel(n);
    double best = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < grid_.dims; ++k)
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        const std::int64_t i = a[k] + sgn;
        if (i < 0 || i >= grid_.shape[k]) continue;
        best = std::max(best, w_[n + sgn * stride[k]].relative(wn.e) - wn.m);
      }
    // wn.m is W_n in units of 2^(256 e_n); the absolute scale 1 is 2^(-256 e_n) in those units.
    const double scale =
        relative ? std::abs(wn.m)
                 : std::ldexp(1.0, static_cast<int>(-XFloat::kShift * std::clamp<std::int64_t>(wn.e, -3, 3)));
    if (!(best > tolerance * scale)) ++flat;
  }
  return flat;
}

}  // namespace hpfvva
