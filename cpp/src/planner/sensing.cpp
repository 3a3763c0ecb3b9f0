#include "hpfvva/planner/sensing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hpfvva {

KnownMap::KnownMap(Grid grid, std::vector<std::uint8_t> truth)
    : grid_(std::move(grid)), truth_(std::move(truth)), state_(grid_.size(), kUnseen), seen_(grid_.size(), -1.0) {
  if (static_cast<std::int64_t>(truth_.size()) != grid_.size())
    throw std::invalid_argument("KnownMap: one truth value per node expected");
}

std::int64_t KnownMap::nearest(const Vec3& p) const {
  Index3 a{0, 0, 0};
  for (int k = 0; k < grid_.dims; ++k)
    a[k] = std::clamp<std::int64_t>(std::llround((p[k] - grid_.lower[k]) / grid_.spacing), 0, grid_.shape[k] - 1);
  return grid_.index(a[0], a[1], a[2]);
}

std::int64_t KnownMap::sense(const Vec3& p, const Vec3& heading, const SensorSettings& s, double t,
                             std::int64_t* changed_occupied, std::int64_t* changed_free) {
  if (!(s.range > 0.0) || !std::isfinite(s.range)) throw std::invalid_argument("sense: range must be positive");
  if (!(s.fov > 0.0 && s.fov <= 360.0)) throw std::invalid_argument("sense: fov must lie in (0, 360]");
  const Grid& g = grid_;
  const int dims = g.dims;
  const double h = g.spacing;
  double hn = 0.0;
  for (int k = 0; k < dims; ++k) hn += heading[k] * heading[k];
  hn = std::sqrt(hn);
  const bool all_around = s.fov >= 360.0 || !(hn > 0.0);
  const double cos_half = std::cos(0.5 * s.fov * M_PI / 180.0);
  const std::int64_t own = nearest(p);
  Index3 lo{0, 0, 0}, hi{0, 0, 0};
  for (int k = 0; k < dims; ++k) {
    lo[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::floor((p[k] - s.range - g.lower[k]) / h)), 0,
                                     g.shape[k] - 1);
    hi[k] = std::clamp<std::int64_t>(static_cast<std::int64_t>(std::ceil((p[k] + s.range - g.lower[k]) / h)), 0,
                                     g.shape[k] - 1);
  }
  std::int64_t added = 0, occ = 0, fre = 0;
  const double step = 0.25 * h;
  for (std::int64_t i = lo[0]; i <= hi[0]; ++i)
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j)
      for (std::int64_t l = lo[2]; l <= hi[2]; ++l) {
        const std::int64_t n = g.index(i, j, l);
        if (state_[n] != kUnseen) continue;
        const Vec3 x = g.node(i, j, l);
        double d[3] = {0.0, 0.0, 0.0}, dist = 0.0;
        for (int k = 0; k < dims; ++k) {
          d[k] = x[k] - p[k];
          dist += d[k] * d[k];
        }
        dist = std::sqrt(dist);
        if (dist > s.range) continue;
        if (!all_around && dist > 0.0) {
          double c = 0.0;
          for (int k = 0; k < dims; ++k) c += d[k] * heading[k];
          if (c < cos_half * dist * hn) continue;
        }
        // Line of sight: the nearest node of every sample along the segment, before the target, must be free
        // (the vehicle's own node excepted: flying within the margin, it may be an obstacle node itself). An
        // obstacle node is also seen past its neighbours within one spacing of it: a ray to a wall's face at a
        // slant crosses the cells of the face's other nodes, and a face with holes would be a way through it.
        // Seeing an obstacle node is never wrong; a free node needs the whole segment clear.
        bool visible = true;
        const int samples = static_cast<int>(std::ceil(dist / step));
        const double last = truth_[n] ? std::max(0.0, 1.0 - h / std::max(dist, 1e-300)) : 1.0;
        for (int q = 1; q < samples && visible; ++q) {
          const double f = static_cast<double>(q) / samples;
          if (f > last) break;
          Vec3 y{p[0], p[1], p[2]};
          for (int k = 0; k < dims; ++k) y[k] = p[k] + f * d[k];
          const std::int64_t m = nearest(y);
          if (m != n && m != own && truth_[m]) visible = false;
        }
        if (!visible) continue;
        state_[n] = truth_[n] ? kSeenOccupied : kSeenFree;
        seen_[n] = t;
        ++added;
        (truth_[n] ? occ : fre) += 1;
      }
  known_ += added;
  if (changed_occupied) *changed_occupied = occ;
  if (changed_free) *changed_free = fre;
  return added;
}

std::vector<std::uint8_t> KnownMap::blocked(bool unknown_is_obstacle) const {
  std::vector<std::uint8_t> out(state_.size());
  for (std::size_t i = 0; i < state_.size(); ++i)
    out[i] = state_[i] == kSeenOccupied || (unknown_is_obstacle && state_[i] == kUnseen);
  return out;
}

}  // namespace hpfvva
