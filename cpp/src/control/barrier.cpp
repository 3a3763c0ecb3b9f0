#include "hpfvva/control/barrier.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "hpfvva/errors.hpp"

namespace hpfvva {

Barrier::Barrier(const Eigen::VectorXd& u_min, const Eigen::VectorXd& u_max) : u_min_(u_min), u_max_(u_max) {
  const Eigen::Index m = std::max(u_min.size(), u_max.size());
  constexpr double inf = std::numeric_limits<double>::infinity();
  if (u_min_.size() == 0) u_min_ = Eigen::VectorXd::Constant(m, -inf);
  if (u_max_.size() == 0) u_max_ = Eigen::VectorXd::Constant(m, inf);
  if (u_min_.size() != u_max_.size()) throw SettingError("u_min", "u_min and u_max have different sizes");
  mode_.assign(static_cast<std::size_t>(u_min_.size()), 0);
  for (Eigen::Index i = 0; i < u_min_.size(); ++i) {
    if (u_min_[i] > u_max_[i]) throw SettingError("u_min", "u_min exceeds u_max");
    if (std::isfinite(u_min_[i]) || std::isfinite(u_max_[i])) bounded_.push_back(static_cast<int>(i));
  }
}

void Barrier::set_cone(int roll, int pitch, double tilt_max) {
  const int m = static_cast<int>(mode_.size());
  if (roll < 0 || pitch < 0 || roll >= m || pitch >= m || roll == pitch)
    throw std::invalid_argument("Barrier::set_cone: bad control indices");
  if (!(tilt_max > 0.0 && tilt_max < 0.5 * M_PI)) throw SettingError("params.tilt_max", "must lie in (0, pi/2)");
  cone_roll_ = roll;
  cone_pitch_ = pitch;
  cone_cos_ = std::cos(tilt_max);
}

double Barrier::cone_value(const double* u) const {
  return std::cos(u[cone_roll_]) * std::cos(u[cone_pitch_]) - cone_cos_;
}

Eigen::Vector2d Barrier::cone_gradient(const double* u) const {
  const double r = u[cone_roll_], p = u[cone_pitch_];
  return {-std::sin(r) * std::cos(p), -std::cos(r) * std::sin(p)};
}

void Barrier::rates(const double* u, const double* q, double* du) const {
  const int m = static_cast<int>(mode_.size());
  for (int i = 0; i < m; ++i) du[i] = mode_[i] != 0 ? 0.0 : q[i];
  if (!cone_held_) return;
  // On the cone: Q less its outward part along grad h (eq. 15-18's hold, for a curved bound), and a pull of
  // rate kConePull back onto h = 0 against the integrator's drift. Box-held components stay 0.
  Eigen::Vector2d n = cone_gradient(u);
  if (mode_[cone_roll_] != 0) n[0] = 0.0;
  if (mode_[cone_pitch_] != 0) n[1] = 0.0;
  const double nn = n.squaredNorm();
  if (!(nn > 0.0)) return;
  const Eigen::Vector2d d(du[cone_roll_], du[cone_pitch_]);
  const double push = n.dot(d);
  Eigen::Vector2d out = d - (std::min(push, 0.0) / nn) * n;
  out -= (kConePull * cone_value(u) / nn) * n;
  du[cone_roll_] = out[0];
  du[cone_pitch_] = out[1];
}

void Barrier::onto_cone(double* u) const {
  if (!has_cone() || cone_value(u) >= 0.0) return;
  // Scale (u_r, u_p) by s in [0, 1] until h = 0 (h is decreasing in s there): bisection to the last bit.
  const double r = u[cone_roll_], p = u[cone_pitch_];
  double lo = 0.0, hi = 1.0;
  for (int it = 0; it < 200 && hi - lo > 1e-16; ++it) {
    const double s = 0.5 * (lo + hi);
    (std::cos(s * r) * std::cos(s * p) - cone_cos_ >= 0.0 ? lo : hi) = s;
  }
  u[cone_roll_] = lo * r;
  u[cone_pitch_] = lo * p;
}

void Barrier::roots(const double* u, const double* q, double* g) const {
  int k = 0;
  for (int i : bounded_) {
    const double lo = u_min_[i], hi = u_max_[i];
    if (mode_[i] == 0) {
      g[k++] = std::isfinite(hi) ? hi - u[i] : 1.0;
      g[k++] = std::isfinite(lo) ? u[i] - lo : 1.0;
    } else {
      g[k++] = mode_[i] * q[i];  // positive while the attractor pushes outward
      g[k++] = 1.0;
    }
  }
  if (has_cone()) {
    if (!cone_held_) {
      g[k++] = cone_value(u);
    } else {
      g[k++] = -cone_gradient(u).dot(Eigen::Vector2d(q[cone_roll_], q[cone_pitch_]));  // > 0 while outward
    }
  }
}

void Barrier::start(const double* u, const double* q) {
  for (int i : bounded_) {
    if (u[i] == u_max_[i] && q[i] > 0.0) mode_[i] = +1;
    if (u[i] == u_min_[i] && q[i] < 0.0) mode_[i] = -1;
    if (mode_[i] != 0) ++switches_;
  }
  if (has_cone() && cone_value(u) <= 0.0 &&
      cone_gradient(u).dot(Eigen::Vector2d(q[cone_roll_], q[cone_pitch_])) < 0.0) {
    cone_held_ = true;
    ++switches_;
  }
}

int Barrier::restart(const double* u, const double* q) {
  int made = 0;
  for (int i : bounded_) {
    if (mode_[i] != 0 && mode_[i] * q[i] <= 0.0) {
      mode_[i] = 0;  // eq. (15)-(18): Q points inward (or vanishes): the control leaves its bound
      ++made;
    } else if (mode_[i] == 0 && ((u[i] >= u_max_[i] && q[i] > 0.0) || (u[i] <= u_min_[i] && q[i] < 0.0))) {
      mode_[i] = u[i] >= u_max_[i] ? +1 : -1;
      ++made;
    }
  }
  if (has_cone()) {
    const double push = cone_gradient(u).dot(Eigen::Vector2d(q[cone_roll_], q[cone_pitch_]));
    if (cone_held_ && push >= 0.0) {
      cone_held_ = false;
      ++made;
    } else if (!cone_held_ && cone_value(u) <= 0.0 && push < 0.0) {
      cone_held_ = true;
      ++made;
    }
  }
  switches_ += made;
  return made;
}

void Barrier::clamp(Eigen::MatrixXd& rows, int offset) const {
  for (int i : bounded_)
    for (Eigen::Index r = 0; r < rows.rows(); ++r)
      rows(r, offset + i) = std::clamp(rows(r, offset + i), u_min_[i], u_max_[i]);
  if (!has_cone()) return;
  std::vector<double> u(mode_.size());
  for (Eigen::Index r = 0; r < rows.rows(); ++r) {
    for (std::size_t i = 0; i < u.size(); ++i) u[i] = rows(r, offset + static_cast<Eigen::Index>(i));
    onto_cone(u.data());
    rows(r, offset + cone_roll_) = u[cone_roll_];
    rows(r, offset + cone_pitch_) = u[cone_pitch_];
  }
}

}  // namespace hpfvva
