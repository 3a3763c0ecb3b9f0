// Two-stage vehicle models of eq. (5): P' = G(lambda), lambda' = F(lambda, u). The Jacobians
// J_lambda = dG/dlambda (eq. 10) and J_u = dF/du (eq. 12) are exact, by automatic differentiation
// (Eigen's AutoDiff module) of the same templated code that evaluates G and F.
#pragma once
#include <Eigen/Dense>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace hpfvva {

using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;

struct ParamInfo {
  std::string name;
  double default_value;
  std::string meaning;
};

// Fixed-capacity storage (no heap) for the per-step evaluations: at most 16 states and 16 controls.
using SmallVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 16, 1>;
using SmallMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 16, 16>;
struct ModelEvaluation {
  Vector3d g;                                             // G(lambda)
  SmallVector f;                                          // F(lambda, u)
  Eigen::Matrix<double, 3, Eigen::Dynamic, 0, 3, 16> jl;  // J_lambda
  SmallMatrix ju;                                         // J_u
};

// Second-order terms of the VVA right-hand side's Jacobian, for weights d (3) and e (n):
// h_g = d^2 (d . G) / d lambda^2 (n x n), f_lambda = dF/dlambda (n x n),
// h_ul = d^2 (e . F) / du dlambda (m x n), h_uu = d^2 (e . F) / du^2 (m x m).
struct SecondOrderTerms {
  MatrixXd h_g, f_lambda, h_ul, h_uu;
};

class VehicleModel {
 public:
  virtual ~VehicleModel() = default;
  virtual std::string name() const = 0;
  virtual std::vector<std::string> state_names() const = 0;    // lambda, the local state
  virtual std::vector<std::string> control_names() const = 0;  // u
  virtual int n_state() const { return static_cast<int>(state_names().size()); }
  virtual int n_control() const { return static_cast<int>(control_names().size()); }

  virtual Vector3d global_velocity(const VectorXd& local_state) const = 0;                              // G
  virtual VectorXd local_dynamics(const VectorXd& local_state, const VectorXd& control) const = 0;      // F
  virtual MatrixXd state_jacobian(const VectorXd& local_state) const = 0;                               // J_lambda
  virtual MatrixXd actuation_jacobian(const VectorXd& local_state, const VectorXd& control) const = 0;  // J_u
  // G, F and both Jacobians at once, without heap allocation (the integrator's right-hand side).
  virtual void evaluate(const double* local_state, const double* control, ModelEvaluation& out) const = 0;
  // Nested automatic differentiation of the same G and F (used once per Jacobian evaluation, not per step).
  virtual void second_order(const double* local_state, const double* control, const double* d, const double* e,
                            SecondOrderTerms& out) const = 0;
  // Values that must stay positive (the model's equations are singular where one reaches 0), with names.
  virtual std::vector<double> regularity(const VectorXd& /*local_state*/) const { return {}; }
  virtual std::vector<std::string> regularity_names() const { return {}; }
  // For each regularity condition, the index in lambda of the state it bounds.
  virtual std::vector<int> regularity_states() const { return {}; }
  // Index of the radial speed in lambda (for the stall test); -1 when there is none.
  virtual int speed_index() const { return 0; }
  // Vehicles that cannot hover (contract v2, "Outcomes"): the stall speed params.v_min, below which the
  // reference never asks the vehicle to fly (0: none), and the radius of the circle it loiters on at a goal
  // (params.loiter_radius; 0: half of goal_tolerance, resolved by the caller).
  // Wind as airspeed drag (contract v3, multirotor): P' = G, and F gains + D w, D = diag(drag()) (the wind
  // leaves the Jacobians of F unchanged). Otherwise the wind enters P' = G + w (contract v2).
  virtual bool airspeed_drag() const { return false; }
  virtual Vector3d drag() const { return Vector3d::Zero(); }
  // A cone the barrier holds on two controls (a multirotor's roll and pitch): true, with their indices and the
  // largest tilt. None for most models.
  virtual bool tilt_cone(int& /*roll*/, int& /*pitch*/, double& /*tilt_max*/) const { return false; }
  // Bounds the barrier holds unless the scenario gives others (+-inf: none), and a start control (hover).
  virtual void default_bounds(VectorXd& lo, VectorXd& hi) const {
    lo = VectorXd::Constant(n_control(), -std::numeric_limits<double>::infinity());
    hi = VectorXd::Constant(n_control(), std::numeric_limits<double>::infinity());
  }
  virtual VectorXd hover_control() const { return VectorXd::Zero(n_control()); }
  double stall_speed() const { return stall_speed_; }
  double loiter_radius() const { return loiter_radius_; }
  void set_flight_envelope(double stall_speed, double loiter_radius);

 protected:
  double stall_speed_ = 0.0, loiter_radius_ = 0.0;
};

// Parameters by name; matrices (the spherical model's actuation) separately.
struct ModelParams {
  std::map<std::string, double> scalars;
  MatrixXd actuation;  // empty: the model's default
};

struct ModelDescription {
  std::string name, description;
  std::vector<std::string> states, controls;
  std::vector<ParamInfo> params;
};

std::vector<ModelDescription> list_models();
// Throws std::invalid_argument naming the unknown model or parameter, or a bad actuation shape.
std::shared_ptr<const VehicleModel> make_model(const std::string& name, const ModelParams& params);

}  // namespace hpfvva
