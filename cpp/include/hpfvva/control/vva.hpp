// The virtual velocity attractor of eq. (14) as a dynamical system in (P, lambda, u): its right-hand side
// (eq. 5, 14, 15), the exact Jacobian of that right-hand side, and the root functions that locate the
// barrier's switches, the model's singular set and obstacle contact.
#pragma once
#include <memory>
#include <vector>

#include "hpfvva/control/barrier.hpp"
#include "hpfvva/control/models.hpp"
#include "hpfvva/control/reference.hpp"
#include "hpfvva/control/wind.hpp"
#include "hpfvva/planner/geometry.hpp"

namespace hpfvva {

struct ControllerSettings {
  double k_u = 1.0;         // K_u of eq. (14)
  // [controller] u_scale (hpfvva): eq. (14) with K_u on the controls measured in these units, u' = K_u S^2 J_u^T
  // (...), S = diag(u_scale) (a positive definite gain: V' = -E^T J_u K_u S^2 J_u^T E <= 0 as before), so that
  // controls of unlike units (a force in newtons and a bank in radians) settle at like rates. Empty: all 1.
  VectorXd u_scale;
  // [controller] lambda_scale (hpfvva): eq. (10) with K_lambda on the local states measured in these units,
  // lambda_r_dot = K_lambda L^2 J_lambda^T P_e, L = diag(lambda_scale) (P_e . J_lambda lambda_r_dot >= 0 still:
  // the kinematic stage's descent holds). A fixed wing in SI flies v in m/s and gamma, psi in radians: J_lambda's
  // angle columns are v times its speed column, and lambda_scale = (1, 1 / v, 1 / v) gives every channel K_lambda.
  // Empty: all 1.
  VectorXd lambda_scale;
  double k_lambda = 1.0;    // K_lambda of eq. (14)
  VectorXd u_min, u_max;    // box of eq. (16), one entry per control (+-inf: unbounded); empty: no bounds
  double barrier_gain = 0;  // K of eq. (17); 0: chosen from the run (Barrier::chosen_gain)
  // Feed the reference's derivative along the motion forward into eq. (10):
  // lambda_r_dot += J_lambda^+ (dP_r_dot/dP) G, which removes the steady lag on curved fields (docs/controller.md).
  bool feed_forward = false;
  double feed_forward_window = 0.05;  // s: the derivative along the motion is taken over this flight time
  // Test hook of proposition 1's proof: hold the local reference lambda_r_dot at this constant.
  bool frozen_local_reference = false;
  VectorXd local_reference;
  // Contract v2, "Wind": eq. (14) enforces G + w = P_r_dot with the known (mean and spatial) wind w, so the
  // controller is asked for the airspeed P_r_dot - w; false: the paper's eq. (14), blind to the wind.
  bool wind_compensation = true;
  // Contract v3, `[controller] lambda_rate`: false ("model") is eq. (14) as printed, lambda' = F(lambda, u) of the
  // controller's model (with the known wind when compensating); true ("measured") takes the plant's lambda' (here,
  // the model plant's: F in the true wind), which gives eq. (14)'s first line integral action on a disturbance.
  bool measured_lambda_rate = false;
  // [controller] lead_time (hpfvva; the sampled controller only): eq. (14) is evaluated at the state predicted this
  // many seconds ahead from the measured state and its filtered rate, which offsets a plant's attitude or motor
  // delay (docs/plants.md, "Lead"). 0: the measured state, as printed.
  double lead_time = 0.0;
  // Turning from rest (docs/controller.md): > 0 takes eq. (10)'s J_lambda columns other than the radial speed's
  // at the lifted speed (lifted_speed below), so that the heading still turns towards the reference at v = 0,
  // where the paper's J_lambda loses rank (docs/paper.md, pitfall 4), and near a goal, where the ramp would take
  // the turning authority with it; the lift fades out as |v| reaches |P_r_dot|, so a vehicle flying at its
  // reference's speed flies eq. (10) as printed. 0: the paper's eq. (10) everywhere.
  double turn_speed = 0.0;
  ControllerSettings() = default;
};

// Everything eq. (14) computes at one state.
struct AttractorRates {
  Vector3d g, pr;                      // G(lambda), the reference the controller receives (P_r_dot, less the known wind
                                       // when compensating, floored at stall): an airspeed
  Vector3d wind = Vector3d::Zero();    // w(P, t), gusts included: P' = G + w
  Vector3d drift = Vector3d::Zero();   // what the wind adds to P': w, or 0 for a model with airspeed drag
  Vector3d ground = Vector3d::Zero();  // the ground velocity asked for: pr plus the wind it was lessened by
  SmallVector f, lam_r, q;             // F(lambda, u + noise), lambda_r_dot (eq. 10), Q (eq. 14)
};

class VvaSystem {
 public:
  // obstacles may be null (no contact roots). The model, field and obstacles must outlive the system.
  VvaSystem(const VehicleModel& model, const ReferenceField& field, const ShapeList* obstacles,
            const ControllerSettings& controller);
  int n() const { return n_; }
  int m() const { return m_; }
  int dim() const { return 3 + n_ + m_; }
  const VehicleModel& model() const { return *model_; }
  const ReferenceField& field() const { return *field_; }
  void set_field(const ReferenceField& field) { field_ = &field; }
  const ControllerSettings& controller() const { return c_; }
  Barrier& barrier() { return barrier_; }
  const Barrier& barrier() const { return barrier_; }
  // Additive control noise: the actuated control is u + noise.
  VectorXd& noise() { return noise_; }
  // K_u S^2 of eq. (14), one entry per control ([controller] u_scale).
  const VectorXd& control_gain() const { return gain_u_; }
  // L^2 of eq. (10), one entry per local state ([controller] lambda_scale).
  const VectorXd& state_weight() const { return weight_l_; }
  // The air the vehicle moves in (null: still air); it must outlive the system.
  void set_wind(const WindField* wind) { wind_ = wind; }
  const WindField* wind() const { return wind_; }
  // The known wind the controller compensates at P (zero without wind or without compensation).
  Vector3d compensated(const Vector3d& p) const;
  // For a model with airspeed drag: the wind the controller's F is given (eq. 14 compares lambda_r_dot with
  // F + D w): the true wind when lambda' is measured, the known one when compensating, else none.
  Vector3d controller_wind(const Vector3d& p, double t) const;

  AttractorRates rates(double t, const double* y) const;  // eq. (10), (14)
  // The reference the controller receives at P with global velocity g: P_r_dot(P) less the compensated wind,
  // and for a vehicle with a stall speed v_min, the part along the heading g/|g| raised to at least v_min
  // (contract v2, "Outcomes").
  Vector3d reference(const Vector3d& p, const Vector3d& g) const;
  // The J_lambda eq. (10) uses at lambda (e: the model evaluated there): e.jl itself, or with turn_speed > 0 its
  // columns other than the speed's taken at the lifted speed sqrt(v^2 + turn_speed^2) (lifted: that state).
  using ForceJacobian = Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 16>;
  ForceJacobian force_jacobian(const double* lam, const double* u, const ModelEvaluation& e, double lifted_v,
                               double* lifted = nullptr) const;
  // The speed eq. (10)'s angle columns are taken at, for the speed state v at P:
  //   sqrt(v^2 + (turn_speed / rho)^2 f),  f = (1 - (v / p)^2)^2 for |v| < p, else 0,
  // with p = |P_r_dot(P) - the compensated wind| and rho = p / speed within [kMinRamp, 1] (the reference's ramp;
  // 1 for a field of speed 0). At rest (f = 1) the heading turns at K_lambda turn_speed speed sin(angle) however
  // close the goal, since the lift grows with 1 / rho as the ramp of slow_radius shrinks P_r_dot; at |v| >= p it
  // is |v|: the paper's columns (C^1 in v, so CVODE sees no kink in the Jacobian's rate of change).
  static constexpr double kMinRamp = 1e-6;
  double lifted_speed(double v, const Vector3d& p) const;
  bool turns_from_rest() const { return c_.turn_speed > 0.0 && model_->speed_index() >= 0; }
  // The feed-forward term J_lambda^+ (dP_r_dot/dP) G (zero unless feed_forward; call only then).
  SmallVector feed_forward(const Vector3d& p, const double* lam, const ModelEvaluation& e) const;
  // Whether eq. (10) carries the feed-forward term anywhere: the controller's feed_forward, or a field that asks
  // for it (a loiter); and the term as flown at P, feed_forward() times the weight (1 with feed_forward, else
  // the field's feed_forward_weight(P)).
  bool uses_feed_forward() const {
    return !c_.frozen_local_reference && (c_.feed_forward || field_->feeds_forward());
  }
  SmallVector flown_feed_forward(const Vector3d& p, const double* lam, const ModelEvaluation& e) const;
  void rhs(double t, const double* y, double* ydot) const;      // eq. (5), (14), (15); P' = G + w(P, t)
  void jacobian(double t, const double* y, double* jac) const;  // column-major, leading dimension dim()
  int n_roots() const;
  void roots(double t, const double* y, double* g) const;
  // Root slots after the barrier's: the model's regularity conditions, then obstacle contact.
  int regularity_slot() const { return barrier_.n_roots(); }
  int contact_slot() const { return has_contact() ? barrier_.n_roots() + n_regular_ : -1; }
  // Run limits (contract v3, "Outcomes, round three"), roots after the contact slot: the world's box on the axes
  // where its bounds are finite (a position leaving it) and a ceiling on the speed |G(lambda)| (inf: none).
  struct Limit {
    int axis;      // 0-2: a face of the box; 3: the speed ceiling
    int side;      // +1 upper bound, -1 lower bound
    double value;  // the bound
  };
  void set_limits(const Vector3d& lower, const Vector3d& upper, double max_speed);
  const std::vector<Limit>& limits() const { return limits_; }
  int limit_slot() const {
    return limits_.empty() ? -1 : barrier_.n_roots() + n_regular_ + (has_contact() ? 1 : 0);
  }
  // stop_on_arrival: a root where the field's distance falls to `distance` (> 0; 0: none), the last slot.
  void set_arrival_distance(double distance) { arrival_ = distance; }
  int arrival_slot() const { return arrival_ > 0.0 ? n_roots() - 1 : -1; }
  bool has_contact() const { return obstacles_ != nullptr && !obstacles_->empty(); }

 private:
  const VehicleModel* model_;
  const ReferenceField* field_;
  const ShapeList* obstacles_;
  ControllerSettings c_;
  Barrier barrier_;
  int n_, m_, n_regular_;
  VectorXd noise_;
  VectorXd gain_u_, weight_l_;
  const WindField* wind_ = nullptr;
  double arrival_ = 0.0;
  std::vector<Limit> limits_;
};

// The turn_speed a scenario gets when it gives none: kRestTurnGain / K_lambda for a model that can come to rest
// (a speed state its regularity conditions do not bound away from 0: the spherical models), so that an untuned
// vehicle turns from rest and near its goal, its heading at rest turning at |P_r_dot| / rho sin(angle), the
// field's speed (docs/controller.md, "Turning from rest"); 0 (eq. (10) as printed) for the others (the fixed
// wings, v > 0).
constexpr double kRestTurnGain = 1.5;
double default_turn_speed(const VehicleModel& model, double k_lambda);

// Q(P, lambda, u) of eq. (14) (no barrier), for tests and diagnostics.
VectorXd attractor_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                        const Vector3d& p, const VectorXd& lam, const VectorXd& u);
// The whole right-hand side of (P, lambda, u) and its Jacobian (held: per control 0 free, +-1 held at a
// bound; empty: all free), for tests and diagnostics.
// With a wind (may be null), at time t.
VectorXd vva_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                  const VectorXd& y, const std::vector<int>& held = {}, const WindField* wind = nullptr,
                  double t = 0.0);
MatrixXd vva_jacobian(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                      const VectorXd& y, const std::vector<int>& held = {}, const WindField* wind = nullptr,
                      double t = 0.0);

}  // namespace hpfvva
