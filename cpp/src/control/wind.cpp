#include "hpfvva/control/wind.hpp"

#include <cmath>
#include <random>
#include <sstream>
#include <string>

#include "hpfvva/errors.hpp"
#include "hpfvva/numerics/interpolation.hpp"

namespace hpfvva {

using Eigen::Matrix2d;
using Eigen::Matrix3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

WindField::WindField(const Vector3d& mean) : mean_(mean) {
  if (!mean.allFinite()) throw SettingError("mean", "must hold finite numbers");
  const Vector3d level(mean[0], mean[1], 0.0);
  if (level.norm() > 0.0) {
    const Vector3d u = level.normalized();
    axes_.col(0) = u;
    axes_.col(1) = Vector3d::UnitZ().cross(u);
    axes_.col(2) = Vector3d::UnitZ();
  }
}

void WindField::set_spatial(int dims, const Vector3d& lower, const Vector3d& spacing,
                            const std::array<std::int64_t, 3>& shape, std::vector<double> wx, std::vector<double> wy,
                            std::vector<double> wz) {
  if (dims < 1 || dims > 3) throw SettingError("file", "the wind grid must have 1 to 3 axes");
  std::int64_t n = 1;
  for (int k = 0; k < dims; ++k) {
    if (shape[k] < 2) throw SettingError("file", "the wind grid needs at least 2 nodes along every axis");
    if (!(spacing[k] > 0.0) || !std::isfinite(spacing[k]))
      throw SettingError("file", "the wind grid's spacing must be positive and finite");
    if (!std::isfinite(lower[k])) throw SettingError("file", "the wind grid's lower corner must be finite");
    n *= shape[k];
  }
  for (int k = dims; k < 3; ++k)
    if (shape[k] != 1) throw SettingError("file", "the wind grid's shape has more axes than its dims");
  for (const auto* w : {&wx, &wy, &wz}) {
    if (static_cast<std::int64_t>(w->size()) != n)
      throw SettingError("file", "wx, wy and wz must have one value per node of the wind grid");
    for (double v : *w)
      if (!std::isfinite(v)) throw SettingError("file", "the wind values must be finite");
  }
  dims_ = dims;
  lower_ = lower;
  spacing_ = spacing;
  shape_ = shape;
  w_[0] = std::move(wx);
  w_[1] = std::move(wy);
  w_[2] = std::move(wz);
}

void WindField::spatial(const Vector3d& p, Vector3d* value, Matrix3d* gradient) const {
  AxisStencil ax[3];
  for (int k = 0; k < 3; ++k) {
    if (k < dims_) {
      ax[k] = axis_stencil(p[k], lower_[k], spacing_[k], shape_[k], false);  // ghosts: linear extrapolation
    } else {
      ax[k].add(0, 1.0, 0.0);
    }
  }
  const std::int64_t s0 = shape_[1] * shape_[2], s1 = shape_[2];
  if (value) value->setZero();
  if (gradient) gradient->setZero();
  for (int a = 0; a < ax[0].count; ++a)
    for (int b = 0; b < ax[1].count; ++b)
      for (int c = 0; c < ax[2].count; ++c) {
        const std::int64_t i = ax[0].idx[a] * s0 + ax[1].idx[b] * s1 + ax[2].idx[c];
        const double wv = ax[0].w[a] * ax[1].w[b] * ax[2].w[c];
        const Vector3d dw(ax[0].dw[a] * ax[1].w[b] * ax[2].w[c], ax[0].w[a] * ax[1].dw[b] * ax[2].w[c],
                          ax[0].w[a] * ax[1].w[b] * ax[2].dw[c]);
        for (int r = 0; r < 3; ++r) {
          const double v = w_[r][i];
          if (value) (*value)[r] += wv * v;
          if (gradient) gradient->row(r) += v * dw.transpose();
        }
      }
}

Vector3d WindField::known(const Vector3d& p) const {
  if (dims_ == 0) return mean_;
  Vector3d s;
  spatial(p, &s, nullptr);
  return mean_ + s;
}

Matrix3d WindField::known_gradient(const Vector3d& p) const {
  if (dims_ == 0) return Matrix3d::Zero();
  Matrix3d g;
  spatial(p, nullptr, &g);
  return g;
}

double WindField::max_known_speed() const {
  if (dims_ == 0) return mean_.norm();
  double best = 0.0;
  for (std::size_t i = 0; i < w_[0].size(); ++i)
    best = std::max(best, (mean_ + Vector3d(w_[0][i], w_[1][i], w_[2][i])).norm());
  return best;
}

// MIL-F-8785C, with tau = L / V and unit white noise xi:
//   longitudinal  H_u(s) = K_u / (1 + tau s)                       R_u(r) = sigma^2 exp(-r / L)
//   lateral, vertical  H_v(s) = K_v (1 + sqrt(3) tau s) / (1 + tau s)^2   R_v(r) = sigma^2 exp(-r / L) (1 - r / (2 L))
// with K chosen so that each component's variance is sigma^2. Sampled exactly at period T: x_{k+1} = Phi x_k + q_k,
// q_k ~ N(0, P - Phi P Phi^T), P the stationary covariance, x_0 ~ N(0, P); so the samples have the forms'
// autocorrelation at every lag k T.
void WindField::set_turbulence(const DrydenSettings& s) {
  if (!(s.intensity >= 0.0) || !std::isfinite(s.intensity)) throw SettingError("intensity", "must not be negative");
  if (!(s.length_scale > 0.0) || !std::isfinite(s.length_scale)) throw SettingError("length_scale", "must be positive");
  if (!(s.airspeed > 0.0) || !std::isfinite(s.airspeed))
    throw SettingError("airspeed", "the Dryden forms need a positive airspeed (the field's speed)");
  if (!(s.period >= 0.0)) throw SettingError("period", "must not be negative");
  if (!(s.t_end > 0.0) || !std::isfinite(s.t_end)) throw SettingError("t_end", "must be positive");
  dryden_ = s;
  samples_.clear();
  if (s.intensity == 0.0) return;
  const double tau = s.length_scale / s.airspeed;
  period_ = s.period > 0.0 ? s.period : std::min(0.05, tau / 20.0);
  const double count = std::ceil(s.t_end / period_) + 3.0;
  if (!(count <= 2e7)) {
    std::ostringstream msg;
    msg << "t_end / the gust sample period (" << period_ << " s) asks for more than 2e7 gust samples";
    throw SettingError("t_end", msg.str());
  }
  const double sigma = s.intensity, T = period_;
  std::mt19937_64 rng(s.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  // Longitudinal: an Ornstein-Uhlenbeck process.
  const double a = std::exp(-T / tau), q = sigma * std::sqrt(-std::expm1(-2.0 * T / tau));
  // Lateral and vertical: x'' + (2 / tau) x' + x / tau^2 = xi, y = K (x + sqrt(3) tau x'); stationary
  // covariance P = diag(tau^3 / 4, tau / 4), so var(x + sqrt(3) tau x') = tau^3 and K = sigma tau^(-3/2).
  Matrix2d P;
  P << tau * tau * tau / 4.0, 0.0, 0.0, tau / 4.0;
  const double e = std::exp(-T / tau);
  Matrix2d Phi;  // exp(A T) of the critically damped pair
  Phi << e * (1.0 + T / tau), e * T, -e * T / (tau * tau), e * (1.0 - T / tau);
  const Matrix2d Q = P - Phi * P * Phi.transpose();
  const Eigen::LLT<Matrix2d> lq(0.5 * (Q + Q.transpose())), lp(P);
  if (lq.info() != Eigen::Success || lp.info() != Eigen::Success)
    throw SettingError("length_scale", "the gust recursion is singular for this length scale and sample period");
  const Matrix2d Lq = lq.matrixL(), Lp = lp.matrixL();
  const Vector2d c = Vector2d(1.0, std::sqrt(3.0) * tau) * (sigma / std::pow(tau, 1.5));
  double xu = sigma * normal(rng);
  Vector2d xv = Lp * Vector2d(normal(rng), normal(rng)), xw = Lp * Vector2d(normal(rng), normal(rng));
  const auto n = static_cast<std::size_t>(count);
  samples_.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    samples_.emplace_back(xu, c.dot(xv), c.dot(xw));
    xu = a * xu + q * normal(rng);
    xv = Phi * xv + Lq * Vector2d(normal(rng), normal(rng));
    xw = Phi * xw + Lq * Vector2d(normal(rng), normal(rng));
  }
}

Vector3d WindField::gust(double t) const {
  if (samples_.empty()) return Vector3d::Zero();
  const auto n = static_cast<std::int64_t>(samples_.size());
  const double u = std::max(t, 0.0) / period_;
  std::int64_t i0 = static_cast<std::int64_t>(std::floor(u));
  if (i0 >= n - 1) return axes_ * samples_.back();
  const double frac = u - static_cast<double>(i0);
  double w[4], dw[4];
  catmull_rom(frac, w, dw);
  Vector3d g = Vector3d::Zero();
  for (int q = 0; q < 4; ++q) {
    const std::int64_t i = std::clamp<std::int64_t>(i0 - 1 + q, 0, n - 1);
    g += w[q] * samples_[static_cast<std::size_t>(i)];
  }
  return axes_ * g;
}

Eigen::MatrixXd WindField::gust_samples() const {
  Eigen::MatrixXd out(static_cast<Eigen::Index>(samples_.size()), 3);
  for (std::size_t k = 0; k < samples_.size(); ++k) out.row(static_cast<Eigen::Index>(k)) = samples_[k].transpose();
  return out;
}

}  // namespace hpfvva
