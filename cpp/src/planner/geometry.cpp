#include "hpfvva/planner/geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hpfvva {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

// Signed distance of a point to an axis-aligned box over n axes, from per-axis offsets q = |p-c| - half.
double box_sdf(const double* q, int n) {
  double outside = 0.0, inside = -kInf;
  for (int k = 0; k < n; ++k) {
    outside += std::max(q[k], 0.0) * std::max(q[k], 0.0);
    inside = std::max(inside, q[k]);
  }
  return std::sqrt(outside) + std::min(inside, 0.0);
}

// 1-D squared distance transform (Felzenszwalb & Huttenlocher) on f, in place, unit spacing `s`.
void edt_1d(std::vector<double>& f, double s) {
  const std::size_t n = f.size();
  std::vector<double> d(n), z(n + 1);
  std::vector<std::size_t> v(n);
  std::size_t k = 0;
  std::size_t first = n;
  for (std::size_t q = 0; q < n; ++q)
    if (std::isfinite(f[q])) {
      first = q;
      break;
    }
  if (first == n) return;  // all infinite
  v[0] = first;
  z[0] = -kInf;
  z[1] = kInf;
  for (std::size_t q = first + 1; q < n; ++q) {
    if (!std::isfinite(f[q])) continue;
    double sq;
    while (true) {
      const double qq = q * s, vv = v[k] * s;
      sq = ((f[q] + qq * qq) - (f[v[k]] + vv * vv)) / (2.0 * (qq - vv));
      if (sq <= z[k] && k > 0) {
        --k;
        continue;
      }
      break;
    }
    if (sq <= z[k]) {  // k == 0
      v[0] = q;
      z[0] = -kInf;
      z[1] = kInf;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = sq;
    z[k + 1] = kInf;
  }
  k = 0;
  for (std::size_t q = 0; q < n; ++q) {
    while (z[k + 1] < q * s) ++k;
    const double dq = (q * s) - (v[k] * s);
    d[q] = dq * dq + f[v[k]];
  }
  f = d;
}
}  // namespace

BoxShape::BoxShape(int d, const Vec3& mn, const Vec3& mx) : min_(mn), max_(mx) {
  dims = d;
  for (int k = 0; k < d; ++k)
    if (!(mx[k] > mn[k])) throw std::invalid_argument("box max must exceed min on every axis");
}

double BoxShape::signed_distance(const Vec3& p) const {
  double q[3];
  for (int k = 0; k < dims; ++k) {
    const double c = 0.5 * (min_[k] + max_[k]), h = 0.5 * (max_[k] - min_[k]);
    q[k] = std::abs(p[k] - c) - h;
  }
  return box_sdf(q, dims);
}

SphereShape::SphereShape(int d, const Vec3& c, double r) : center_(c), radius_(r) {
  dims = d;
  if (!(r > 0.0)) throw std::invalid_argument("radius must be positive");
}

double SphereShape::signed_distance(const Vec3& p) const {
  double s = 0.0;
  for (int k = 0; k < dims; ++k) s += (p[k] - center_[k]) * (p[k] - center_[k]);
  return std::sqrt(s) - radius_;
}

Bounds SphereShape::bounds() const {
  Bounds b{center_, center_};
  for (int k = 0; k < dims; ++k) {
    b.lo[k] -= radius_;
    b.hi[k] += radius_;
  }
  return b;
}

CylinderShape::CylinderShape(double cx, double cy, double r, double z0, double z1)
    : cx_(cx), cy_(cy), radius_(r), z_min_(z0), z_max_(z1) {
  dims = 3;
  if (!(r > 0.0)) throw std::invalid_argument("radius must be positive");
  if (!(z1 > z0)) throw std::invalid_argument("z_max must exceed z_min");
}

double CylinderShape::signed_distance(const Vec3& p) const {
  const double q[2] = {std::hypot(p[0] - cx_, p[1] - cy_) - radius_,
                       std::abs(p[2] - 0.5 * (z_min_ + z_max_)) - 0.5 * (z_max_ - z_min_)};
  return box_sdf(q, 2);
}

Bounds CylinderShape::bounds() const {
  return {{cx_ - radius_, cy_ - radius_, z_min_}, {cx_ + radius_, cy_ + radius_, z_max_}};
}

ImageShape::ImageShape(int d, std::int64_t layers, std::int64_t rows, std::int64_t cols,
                       std::vector<std::uint8_t> occupied, double x0, double x1, double y0, double y1, double z0,
                       double z1, double yaw)
    : layers_(layers),
      rows_(rows),
      cols_(cols),
      occ_(std::move(occupied)),
      x_min_(x0),
      x_max_(x1),
      y_min_(y0),
      y_max_(y1),
      z_min_(z0),
      z_max_(z1),
      yaw_(yaw),
      cos_(std::cos(yaw)),
      sin_(std::sin(yaw)) {
  dims = d;
  if (!std::isfinite(yaw)) throw std::invalid_argument("image yaw must be finite");
  if (yaw != 0.0 && layers > 1) throw std::invalid_argument("a voxel map cannot be turned (yaw applies to 2-D maps)");
  if (yaw == 0.0) cos_ = 1.0, sin_ = 0.0;
  if (layers < 1 || rows < 1 || cols < 1 || static_cast<std::int64_t>(occ_.size()) != layers * rows * cols)
    throw std::invalid_argument("image size does not match its occupancy data");
  if (layers > 1 && d != 3) throw std::invalid_argument("a map with several layers needs a 3-D world");
  if (!(x1 > x0) || !(y1 > y0)) throw std::invalid_argument("image extent must be positive");
  if (d == 3 && !(z1 > z0)) throw std::invalid_argument("z_max must exceed z_min");
  px_ = (x1 - x0) / cols;
  py_ = (y1 - y0) / rows;
  pz_ = d == 3 ? (z1 - z0) / layers : 0.0;
  // Exact EDT to occupied cell centres (columns spaced px_, rows py_, layers pz_), squared until the last pass.
  const std::int64_t plane = rows * cols;
  center_dist_.assign(layers * plane, kInf);
  for (std::int64_t i = 0; i < layers * plane; ++i)
    if (occ_[i]) center_dist_[i] = 0.0;
  std::vector<double> line;
  auto pass = [&](std::int64_t n, std::int64_t stride, double spacing, std::int64_t start) {
    line.resize(n);
    for (std::int64_t i = 0; i < n; ++i) line[i] = center_dist_[start + i * stride];
    edt_1d(line, spacing);
    for (std::int64_t i = 0; i < n; ++i) center_dist_[start + i * stride] = line[i];
  };
  for (std::int64_t l = 0; l < layers; ++l)
    for (std::int64_t r = 0; r < rows; ++r) pass(cols, 1, px_, l * plane + r * cols);
  for (std::int64_t l = 0; l < layers; ++l)
    for (std::int64_t c = 0; c < cols; ++c) pass(rows, cols, py_, l * plane + c);
  if (layers > 1)
    for (std::int64_t i = 0; i < plane; ++i) pass(layers, plane, pz_, i);
  for (double& v : center_dist_) v = std::sqrt(v);
}

Bounds ImageShape::cell_bounds(std::int64_t l, std::int64_t r, std::int64_t c) const {
  const double x = x_min_ + c * px_, y = y_max_ - (r + 1) * py_;
  if (layers_ == 1) return {{x, y, z_min_}, {x + px_, y + py_, z_max_}};
  const double z = z_min_ + l * pz_;
  return {{x, y, z}, {x + px_, y + py_, z + pz_}};
}

Vec3 ImageShape::to_map(const Vec3& p) const {
  if (yaw_ == 0.0) return p;
  const double dx = p[0] - x_min_, dy = p[1] - y_min_;
  return {x_min_ + cos_ * dx + sin_ * dy, y_min_ - sin_ * dx + cos_ * dy, p[2]};
}

Vec3 ImageShape::to_world(const Vec3& q) const {
  if (yaw_ == 0.0) return q;
  const double dx = q[0] - x_min_, dy = q[1] - y_min_;
  return {x_min_ + cos_ * dx - sin_ * dy, y_min_ + sin_ * dx + cos_ * dy, q[2]};
}

Bounds ImageShape::world_bounds(const Bounds& b) const {
  if (yaw_ == 0.0) return b;
  Bounds out{{kInf, kInf, b.lo[2]}, {-kInf, -kInf, b.hi[2]}};
  for (int corner = 0; corner < 4; ++corner) {
    const Vec3 w = to_world({corner & 1 ? b.hi[0] : b.lo[0], corner & 2 ? b.hi[1] : b.lo[1], b.lo[2]});
    for (int k = 0; k < 2; ++k) {
      out.lo[k] = std::min(out.lo[k], w[k]);
      out.hi[k] = std::max(out.hi[k], w[k]);
    }
  }
  return out;
}

double ImageShape::signed_distance(const Vec3& world_p) const {
  const Vec3 p = to_map(world_p);  // a turn about (x_min, y_min): distances are the map frame's
  // Outside-only distance (0 inside an occupied cell): enough for collision tests and clearance. The cell holding
  // p (clamped to the map) gives, by its centre's EDT value, a bound on the nearest occupied cell; every cell that
  // could be nearer has its centre within `radius` of that cell's centre.
  const bool voxels = layers_ > 1;
  auto cell = [](double t, std::int64_t n) {
    return std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor(t)), 0, n - 1);
  };
  const std::int64_t c0 = cell((p[0] - x_min_) / px_, cols_), r0 = cell((y_max_ - p[1]) / py_, rows_);
  const std::int64_t l0 = voxels ? cell((p[2] - z_min_) / pz_, layers_) : 0;
  const double dc = center_dist_[(l0 * rows_ + r0) * cols_ + c0];
  if (!std::isfinite(dc)) return kInf;
  const double ex = p[0] - (x_min_ + (c0 + 0.5) * px_), ey = p[1] - (y_max_ - (r0 + 0.5) * py_);
  const double ez = voxels ? p[2] - (z_min_ + (l0 + 0.5) * pz_) : 0.0;
  const double offset = std::sqrt(ex * ex + ey * ey + ez * ez);
  const double radius = dc + 2.0 * offset + std::sqrt(px_ * px_ + py_ * py_ + pz_ * pz_);
  const std::int64_t cr = static_cast<std::int64_t>(std::ceil(radius / px_)) + 1;
  const std::int64_t rr = static_cast<std::int64_t>(std::ceil(radius / py_)) + 1;
  const std::int64_t lr = voxels ? static_cast<std::int64_t>(std::ceil(radius / pz_)) + 1 : 0;
  double best2 = kInf;
  for (std::int64_t l = std::max<std::int64_t>(0, l0 - lr); l <= std::min(layers_ - 1, l0 + lr); ++l)
    for (std::int64_t r = std::max<std::int64_t>(0, r0 - rr); r <= std::min(rows_ - 1, r0 + rr); ++r)
      for (std::int64_t c = std::max<std::int64_t>(0, c0 - cr); c <= std::min(cols_ - 1, c0 + cr); ++c) {
        if (!occupied(l, r, c)) continue;
        const Bounds b = cell_bounds(l, r, c);
        const double dx = std::max({b.lo[0] - p[0], 0.0, p[0] - b.hi[0]});
        const double dy = std::max({b.lo[1] - p[1], 0.0, p[1] - b.hi[1]});
        const double dz = dims == 3 ? std::max({b.lo[2] - p[2], 0.0, p[2] - b.hi[2]}) : 0.0;
        best2 = std::min(best2, dx * dx + dy * dy + dz * dz);
      }
  return std::sqrt(best2);
}

Bounds ImageShape::bounds() const { return world_bounds({{x_min_, y_min_, z_min_}, {x_max_, y_max_, z_max_}}); }

double signed_distance(const ShapeList& shapes, const Vec3& p) {
  double d = kInf;
  for (const auto& s : shapes) d = std::min(d, s->signed_distance(p));
  return d;
}

namespace {
// Visit the node index range covering [lo - pad, hi + pad] on each axis.
template <class F>
void for_nodes_in(const Grid& g, const Vec3& lo, const Vec3& hi, double pad, std::int64_t first, std::int64_t last,
                  F&& f) {
  std::int64_t a[3], b[3];
  for (int k = 0; k < 3; ++k) {
    if (k >= g.dims) {
      a[k] = 0;
      b[k] = 0;
      continue;
    }
    a[k] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::floor((lo[k] - pad - g.lower[k]) / g.spacing)));
    b[k] = std::min<std::int64_t>(g.shape[k] - 1,
                                  static_cast<std::int64_t>(std::ceil((hi[k] + pad - g.lower[k]) / g.spacing)));
  }
  a[0] = std::max(a[0], first);
  b[0] = std::min(b[0], last - 1);
  for (std::int64_t i = a[0]; i <= b[0]; ++i)
    for (std::int64_t j = a[1]; j <= b[1]; ++j)
      for (std::int64_t k = a[2]; k <= b[2]; ++k) f(g.index(i, j, k), g.node(i, j, k));
}
}  // namespace

std::vector<std::uint8_t> mark_nodes(const Grid& grid, const ShapeList& shapes, double inflation, std::int64_t first,
                                     std::int64_t last) {
  std::vector<std::uint8_t> mask(grid.size(), 0);
  if (last < 0) last = grid.shape[0];
  for (const auto& s : shapes) {
    if (const auto* img = dynamic_cast<const ImageShape*>(s.get())) {
      // Per occupied cell: nodes within `inflation` of its box.
      for (std::int64_t l = 0; l < img->layers_; ++l)
        for (std::int64_t r = 0; r < img->rows_; ++r)
          for (std::int64_t c = 0; c < img->cols_; ++c) {
            if (!img->occupied(l, r, c)) continue;
            const Bounds b = img->cell_bounds(l, r, c);  // in the map's frame
            const Bounds w = img->world_bounds(b);
            for_nodes_in(grid, w.lo, w.hi, inflation, first, last, [&](std::int64_t n, const Vec3& node) {
              if (mask[n]) return;
              const Vec3 p = img->to_map(node);
              double q[3];
              for (int k = 0; k < grid.dims; ++k)
                q[k] = std::abs(p[k] - 0.5 * (b.lo[k] + b.hi[k])) - 0.5 * (b.hi[k] - b.lo[k]);
              if (box_sdf(q, grid.dims) < inflation - grid.tie()) mask[n] = 1;  // on the margin: free
            });
          }
      continue;
    }
    const Bounds b = s->bounds();
    for_nodes_in(grid, b.lo, b.hi, inflation, first, last, [&](std::int64_t n, const Vec3& p) {
      if (!mask[n] && s->signed_distance(p) < inflation - grid.tie()) mask[n] = 1;  // on the margin: free
    });
  }
  return mask;
}

}  // namespace hpfvva
