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
}

void Barrier::start(const double* u, const double* q) {
  for (int i : bounded_) {
    if (u[i] == u_max_[i] && q[i] > 0.0) mode_[i] = +1;
    if (u[i] == u_min_[i] && q[i] < 0.0) mode_[i] = -1;
    if (mode_[i] != 0) ++switches_;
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
  switches_ += made;
  return made;
}

void Barrier::clamp(Eigen::MatrixXd& rows, int offset) const {
  for (int i : bounded_)
    for (Eigen::Index r = 0; r < rows.rows(); ++r)
      rows(r, offset + i) = std::clamp(rows(r, offset + i), u_min_[i], u_max_[i]);
}

}  // namespace hpfvva
