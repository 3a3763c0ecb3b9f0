// Reference velocity fields P_r_dot(P) (contract v1, "Exact definitions"; orbit and spiral in docs/).
#pragma once
#include <memory>
#include <string>

#include "hpfvva/control/models.hpp"
#include "hpfvva/control/wind.hpp"
#include "hpfvva/planner/field.hpp"

namespace hpfvva {

class ReferenceField {
 public:
  virtual ~ReferenceField() = default;
  virtual Vector3d velocity(const Vector3d& p) const = 0;  // P_r_dot
  // Distance used by the run status: to the target or goal (point fields) or to the path (line, orbit, spiral).
  virtual double distance(const Vector3d& p) const = 0;
  // Distance for arrival (arrival_time, stop_on_arrival): to the target point or the path. The same as
  // distance() but for a loiter, whose distance() is to its circle.
  virtual double arrival_distance(const Vector3d& p) const { return distance(p); }
  // The weight in [0, 1] of the feed-forward term the field asks for at P whatever the controller's feed_forward
  // (a loiter's circle, which the feedback of eq. (14) alone cannot hold at the stall speed); 0 for most fields.
  virtual double feed_forward_weight(const Vector3d& /*p*/) const { return 0.0; }
  virtual bool feeds_forward() const { return false; }
  virtual std::string kind() const = 0;
  double speed = 1.0;
};

class AttractorField : public ReferenceField {
 public:
  AttractorField(Vector3d target, double speed, double slow_radius);
  Vector3d velocity(const Vector3d& p) const override;
  double distance(const Vector3d& p) const override { return (target_ - p).norm(); }
  std::string kind() const override { return "attractor"; }
  Vector3d target_;
  double slow_radius_;
};

class LineField : public ReferenceField {
 public:
  LineField(Vector3d point, Vector3d direction, double speed, double approach_angle, double gain);
  Vector3d velocity(const Vector3d& p) const override;
  double distance(const Vector3d& p) const override;
  std::string kind() const override { return "line"; }
  Vector3d point_, q_;
  double approach_angle_, gain_;
};

// A horizontal loiter circle of radius R about (cx, cy) at altitude h, flown counter-clockwise (seen from
// +z) or clockwise: v_xy = speed (cos a t + sin a r_in), a = approach_angle (2/pi) atan(gain (rho - R)),
// t the tangent, r_in the inward radial unit; v_z = altitude_gain (h - z).
class OrbitField : public ReferenceField {
 public:
  OrbitField(double cx, double cy, double radius, double altitude, double speed, bool clockwise, double approach_angle,
             double gain, double altitude_gain);
  Vector3d velocity(const Vector3d& p) const override;
  double distance(const Vector3d& p) const override;
  std::string kind() const override { return "orbit"; }
  double cx_, cy_, radius_, altitude_;
  bool clockwise_;
  double approach_angle_, gain_, altitude_gain_;
};

// Climb to altitude h, then an expanding Archimedean search spiral about (cx, cy), arms `spacing` apart:
// v_z = clamp(altitude_gain (h - z), -speed, speed); the horizontal part, of magnitude
// sqrt(speed^2 - v_z^2), runs along the spiral's tangent (rho t + spacing/(2 pi) r_out) / |...|.
class SpiralField : public ReferenceField {
 public:
  SpiralField(double cx, double cy, double altitude, double spacing, double speed, double altitude_gain);
  Vector3d velocity(const Vector3d& p) const override;
  double distance(const Vector3d& p) const override;  // altitude error (the pattern covers the plane)
  std::string kind() const override { return "spiral"; }
  double cx_, cy_, altitude_, spacing_, altitude_gain_;
};

// The harmonic field of eq. (1): speed * ramp * (-grad V / |grad V|), ramp = min(1, d / slow_radius); on a
// 2-D world the z part is altitude_gain (altitude - z). Inside the goal region, where V = 0 and the
// gradient vanishes, the direction is the attractor's, (goal - P) / |goal - P|.
class HarmonicReference : public ReferenceField {
 public:
  HarmonicReference(std::shared_ptr<const HarmonicField> field, Vector3d goal, double goal_radius, double speed,
                    double slow_radius, double altitude, double altitude_gain);
  Vector3d velocity(const Vector3d& p) const override;
  double distance(const Vector3d& p) const override;
  std::string kind() const override { return wind_ ? "drift" : "harmonic"; }
  // The drift field's reference (contract v2, [field] type = "drift"): `speed` is the airspeed, and the ground
  // velocity asked for along the field's direction d is the wind triangle's, d (w.d + sqrt(speed^2 - |w|^2 +
  // (w.d)^2)) with the known wind w (over the world's axes; max(w.d, 0) where the wind is too strong to hold d).
  void fly_airspeed(std::shared_ptr<const WindField> wind) { wind_ = std::move(wind); }
  // The ground speed along unit direction dir at p (speed without a wind).
  double ground_speed(const Vector3d& p, const Vec3& dir) const;
  // [field] max_acceleration (hpfvva; docs/controller.md, "Turns the vehicle can fly"): the speed asked for is
  // capped so that flying the field's streamline at it asks for at most `a` of turning, v^2 kappa <= a, and of
  // braking to each turn ahead: v(p) <= min_i sqrt(a / kappa(q_i) + 2 a s_i) over points q_i marched along the
  // streamline from p (steps of half a grid spacing, s_i the arc length) out to the braking distance
  // speed^2 / (2 a).
  // 0: no cap (eq. (1)'s speed).
  void limit_acceleration(double a);
  double max_acceleration() const { return max_acceleration_; }
  // The cap above at p (infinity without one, or where the field has no direction).
  double acceleration_speed(const Vector3d& p) const;
  // The curvature |d n / ds| of the streamline through p (n the field's unit direction, a central difference
  // along n over two grid spacings: the interpolated field's streamlines kink at the cells' faces, and a shorter
  // base reads those kinks); -1 where the field has no direction there.
  double curvature(const Vector3d& p) const;
  std::shared_ptr<const HarmonicField> field_;
  Vector3d goal_;
  double goal_radius_, slow_radius_, altitude_, altitude_gain_, max_acceleration_ = 0.0;
  std::shared_ptr<const WindField> wind_;
};

// A goal field for a vehicle that cannot hover (contract v2, "Outcomes"): the inner field far from the goal,
// blending (smoothstep in the horizontal distance rho, from 2 R_b down to R_b, R_b = blend_radius) into a loiter
// orbit of radius R about the goal at the stall speed, flown counter-clockwise, with the approach gain 1 / R.
// distance() is to the loiter circle (in the horizontal plane through the goal; with its altitude in 3-D
// worlds), arrival_distance() to the goal point (the inner field's distance). With feed_forward, the loiter
// asks for the feed-forward term with the weight of its orbit in the blend (1 inside R_b, 0 beyond 2 R_b), so a
// vehicle holds the circle with the gains it flies (contract v3, "Outcomes, round three", loiter).
class LoiterField : public ReferenceField {
 public:
  LoiterField(std::shared_ptr<const ReferenceField> inner, Vector3d goal, double radius, double loiter_speed,
              double blend_radius, bool planar, bool feed_forward = true);
  Vector3d velocity(const Vector3d& p) const override;
  double distance(const Vector3d& p) const override;
  double arrival_distance(const Vector3d& p) const override { return inner_->distance(p); }
  double feed_forward_weight(const Vector3d& p) const override;
  bool feeds_forward() const override { return feed_forward_; }
  double blend(const Vector3d& p) const;  // the inner field's weight: 1 beyond 2 R_b, 0 inside R_b
  std::string kind() const override { return "loiter(" + inner_->kind() + ")"; }
  std::shared_ptr<const ReferenceField> inner_;
  Vector3d goal_;
  double radius_, blend_radius_;
  bool planar_, feed_forward_;
  OrbitField orbit_;
};

// A constant reference velocity (the "frozen reference" of the proofs).
class UniformField : public ReferenceField {
 public:
  explicit UniformField(Vector3d v) : v_(v) { speed = v.norm(); }
  Vector3d velocity(const Vector3d&) const override { return v_; }
  double distance(const Vector3d&) const override { return 0.0; }
  std::string kind() const override { return "uniform"; }
  Vector3d v_;
};

}  // namespace hpfvva
