#include "hpfvva/control/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace hpfvva {

AttractorField::AttractorField(Vector3d target, double s, double slow) : target_(target), slow_radius_(slow) {
  speed = s;
}

Vector3d AttractorField::velocity(const Vector3d& p) const {
  const Vector3d e = target_ - p;
  const double d = e.norm();
  if (d == 0.0) return Vector3d::Zero();
  const double ramp = slow_radius_ > 0.0 ? std::min(1.0, d / slow_radius_) : 1.0;
  return speed * ramp * e / d;
}

LineField::LineField(Vector3d point, Vector3d direction, double s, double a, double k)
    : point_(point), q_(direction.normalized()), approach_angle_(a), gain_(k) {
  speed = s;
  if (!(direction.norm() > 0.0)) throw std::invalid_argument("line direction must not be zero");
}

Vector3d LineField::velocity(const Vector3d& p) const {
  const Vector3d foot = point_ + (p - point_).dot(q_) * q_;
  const Vector3d w = foot - p;
  const double d = w.norm();
  const Vector3d e = d > 0.0 ? Vector3d(w / d) : Vector3d::Zero();
  const double a = approach_angle_ * (2.0 / M_PI) * std::atan(gain_ * d);
  return speed * (std::cos(a) * q_ + std::sin(a) * e);
}

double LineField::distance(const Vector3d& p) const {
  const Vector3d foot = point_ + (p - point_).dot(q_) * q_;
  return (foot - p).norm();
}

OrbitField::OrbitField(double cx, double cy, double r, double h, double s, bool cw, double a, double k, double kz)
    : cx_(cx), cy_(cy), radius_(r), altitude_(h), clockwise_(cw), approach_angle_(a), gain_(k), altitude_gain_(kz) {
  speed = s;
  if (!(r > 0.0)) throw std::invalid_argument("orbit radius must be positive");
}

Vector3d OrbitField::velocity(const Vector3d& p) const {
  const double dx = p[0] - cx_, dy = p[1] - cy_, rho = std::hypot(dx, dy);
  Vector3d out = Vector3d::Zero();
  if (rho > 0.0) {
    const Vector3d r_out(dx / rho, dy / rho, 0.0);
    const Vector3d t = clockwise_ ? Vector3d(r_out[1], -r_out[0], 0.0) : Vector3d(-r_out[1], r_out[0], 0.0);
    const double a = approach_angle_ * (2.0 / M_PI) * std::atan(gain_ * (rho - radius_));
    out = speed * (std::cos(a) * t - std::sin(a) * r_out);
  } else {
    out = Vector3d(speed, 0.0, 0.0);  // at the centre: leave along +x
  }
  out[2] = altitude_gain_ * (altitude_ - p[2]);
  return out;
}

double OrbitField::distance(const Vector3d& p) const {
  return std::hypot(std::hypot(p[0] - cx_, p[1] - cy_) - radius_, p[2] - altitude_);
}

SpiralField::SpiralField(double cx, double cy, double h, double spacing, double s, double kz)
    : cx_(cx), cy_(cy), altitude_(h), spacing_(spacing), altitude_gain_(kz) {
  speed = s;
  if (!(spacing > 0.0)) throw std::invalid_argument("spiral spacing must be positive");
}

Vector3d SpiralField::velocity(const Vector3d& p) const {
  const double vz = std::clamp(altitude_gain_ * (altitude_ - p[2]), -speed, speed);
  const double vh = std::sqrt(std::max(0.0, speed * speed - vz * vz));
  const double dx = p[0] - cx_, dy = p[1] - cy_, rho = std::hypot(dx, dy);
  Vector3d dir;
  if (rho > 0.0) {
    const Vector3d r_out(dx / rho, dy / rho, 0.0), t(-dy / rho, dx / rho, 0.0);
    dir = (rho * t + spacing_ / (2.0 * M_PI) * r_out).normalized();
  } else {
    dir = Vector3d(1.0, 0.0, 0.0);
  }
  Vector3d out = vh * dir;
  out[2] = vz;
  return out;
}

double SpiralField::distance(const Vector3d& p) const { return std::abs(p[2] - altitude_); }

HarmonicReference::HarmonicReference(std::shared_ptr<const HarmonicField> field, Vector3d goal, double goal_radius,
                                     double s, double slow, double altitude, double kz)
    : field_(std::move(field)),
      goal_(goal),
      goal_radius_(goal_radius),
      slow_radius_(slow),
      altitude_(altitude),
      altitude_gain_(kz) {
  speed = s;
}

Vector3d HarmonicReference::velocity(const Vector3d& p) const {
  const int dims = field_->grid().dims;
  Vec3 q{p[0], p[1], dims == 3 ? p[2] : 0.0}, dir;
  Vector3d out = Vector3d::Zero();
  const double d = distance(p);
  const double ramp = slow_radius_ > 0.0 ? std::min(1.0, d / slow_radius_) : 1.0;
  bool have = false;
  if (d <= goal_radius_) {
    if (d > 0.0) {
      dir = {0.0, 0.0, 0.0};
      for (int k = 0; k < dims; ++k) dir[k] = (goal_[k] - p[k]) / d;
      have = true;
    }
  } else {
    have = field_->direction(q, dir);
  }
  if (have) {
    double v = ground_speed(p, dir) * ramp;
    if (max_acceleration_ > 0.0 && d > goal_radius_) v = std::min(v, acceleration_speed(p));
    for (int k = 0; k < dims; ++k) out[k] = v * dir[k];
  }
  if (dims == 2) out[2] = altitude_gain_ * (altitude_ - p[2]);
  return out;
}

void HarmonicReference::limit_acceleration(double a) {
  if (!(a >= 0.0) || !std::isfinite(a)) throw std::invalid_argument("max_acceleration must be >= 0");
  max_acceleration_ = a;
}

double HarmonicReference::curvature(const Vector3d& p) const {
  const int dims = field_->grid().dims;
  const double h = field_->grid().spacing;
  Vec3 q{p[0], p[1], dims == 3 ? p[2] : 0.0}, n, na, nb;
  if (!field_->direction(q, n)) return -1.0;
  Vec3 a = q, b = q;
  for (int k = 0; k < dims; ++k) {
    a[k] += h * n[k];
    b[k] -= h * n[k];
  }
  if (!field_->direction(a, na) || !field_->direction(b, nb)) return -1.0;
  double s = 0.0;
  for (int k = 0; k < dims; ++k) s += (na[k] - nb[k]) * (na[k] - nb[k]);
  return std::sqrt(s) / (2.0 * h);
}

double HarmonicReference::acceleration_speed(const Vector3d& p) const {
  const double a = max_acceleration_;
  double best = std::numeric_limits<double>::infinity();
  if (!(a > 0.0)) return best;
  const int dims = field_->grid().dims;
  const double h = 0.5 * field_->grid().spacing;  // the march's step
  const double top = wind_ ? speed + wind_->known(p).norm() : speed;  // the fastest ground speed asked for
  const double reach = top * top / (2.0 * a);  // the braking distance from it
  Vector3d q = p;
  for (double s = 0.0; s <= reach + 0.5 * h; s += h) {
    if (distance(q) <= goal_radius_) break;  // the goal region: the ramp's own slowing takes over
    const double kappa = curvature(q);
    if (kappa < 0.0) break;  // no direction (an obstacle, the grid's edge): nothing ahead to brake for
    if (kappa > 0.0) best = std::min(best, std::sqrt(a / kappa + 2.0 * a * s));
    Vec3 qq{q[0], q[1], dims == 3 ? q[2] : 0.0}, n;
    if (!field_->direction(qq, n)) break;
    for (int k = 0; k < dims; ++k) q[k] += h * n[k];
  }
  return best;
}

double HarmonicReference::ground_speed(const Vector3d& p, const Vec3& dir) const {
  if (!wind_) return speed;
  const int dims = field_->grid().dims;
  const Vector3d w = wind_->known(p);
  double wd = 0.0, w2 = 0.0;
  for (int k = 0; k < dims; ++k) {
    wd += w[k] * dir[k];
    w2 += w[k] * w[k];
  }
  const double disc = speed * speed - w2 + wd * wd;
  return disc >= 0.0 ? wd + std::sqrt(disc) : std::max(wd, 0.0);
}

double HarmonicReference::distance(const Vector3d& p) const {
  const int dims = field_->grid().dims;
  double s = 0.0;
  for (int k = 0; k < dims; ++k) s += (p[k] - goal_[k]) * (p[k] - goal_[k]);
  return std::sqrt(s);
}

LoiterField::LoiterField(std::shared_ptr<const ReferenceField> inner, Vector3d goal, double radius, double loiter_speed,
                         double blend_radius, bool planar, bool feed_forward)
    : inner_(std::move(inner)),
      goal_(goal),
      radius_(radius),
      blend_radius_(blend_radius),
      planar_(planar),
      feed_forward_(feed_forward),
      orbit_(goal[0], goal[1], radius, goal[2], loiter_speed, false, 0.5 * M_PI, 1.0 / radius, 1.0) {
  if (!inner_) throw std::invalid_argument("LoiterField: no inner field");
  if (!(radius > 0.0)) throw std::invalid_argument("loiter radius must be positive");
  if (!(blend_radius > radius)) throw std::invalid_argument("the loiter blend radius must exceed its radius");
  if (!(loiter_speed > 0.0)) throw std::invalid_argument("the loiter speed must be positive");
  speed = inner_->speed;
}

double LoiterField::blend(const Vector3d& p) const {
  const double rho = std::hypot(p[0] - goal_[0], p[1] - goal_[1]);
  const double s = std::clamp((rho - blend_radius_) / blend_radius_, 0.0, 1.0);
  return s * s * (3.0 - 2.0 * s);  // 1 beyond 2 R_b, 0 inside R_b
}

double LoiterField::feed_forward_weight(const Vector3d& p) const { return feed_forward_ ? 1.0 - blend(p) : 0.0; }

Vector3d LoiterField::velocity(const Vector3d& p) const {
  const Vector3d far = inner_->velocity(p);
  const double w = blend(p);
  if (w >= 1.0) return far;
  Vector3d near = orbit_.velocity(p);
  if (planar_) near[2] = far[2];  // a 2-D world: the inner field holds the altitude
  return w * far + (1.0 - w) * near;
}

double LoiterField::distance(const Vector3d& p) const {
  const double rho = std::hypot(p[0] - goal_[0], p[1] - goal_[1]);
  return planar_ ? std::abs(rho - radius_) : std::hypot(rho - radius_, p[2] - goal_[2]);
}

}  // namespace hpfvva
