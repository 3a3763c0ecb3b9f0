// The virtual velocity attractor of eq. (14) with the barrier of eq. (15)-(18), integrated as one stiff
// system (P, lambda, u) by SUNDIALS CVODE (BDF, Newton iterations, dense direct linear solver).
#pragma once
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "hpfvva/geometry.hpp"
#include "hpfvva/models.hpp"
#include "hpfvva/reference.hpp"

namespace hpfvva {

struct ControllerSettings {
  double k_u = 1.0;         // K_u
  double k_lambda = 1.0;    // K_lambda
  VectorXd u_min, u_max;    // box of eq. (16), one entry per control (+-inf: unbounded); empty: no bounds
  double barrier_gain = 0;  // K of eq. (17); 0: chosen from the run (max |Q| where the barrier acts)
  // Test hook of proposition 1's proof: hold the local reference lambda_r_dot at this constant.
  bool frozen_local_reference = false;
  VectorXd local_reference;
  ControllerSettings() = default;
};

struct SimulationSettings {
  double t_end = 30.0;
  double output_dt = 0.01;
  double rtol = 1e-6;
  double atol = 1e-9;
  VectorXd noise_std;  // additive Gaussian control noise, one entry per control (empty: none)
  std::uint64_t noise_seed = 0;
  double noise_rate = 20.0;  // the noise is held constant over 1 / rate
  long max_steps = 2000000;
  long max_events = 200000;
  // Vector, matrix and LU kernels compiled with the core (true) or Debian's SUNDIALS ones (false: the
  // benchmark's baseline; the integration is the same up to rounding).
  bool compiled_kernels = true;
  // CVODE's Newton matrix from the exact Jacobian of the whole right-hand side (true) or from CVODE's
  // difference quotients (false: the default, measured 5-8% faster for the same Newton iterations).
  bool exact_jacobian = false;
  SimulationSettings() = default;
};

struct SimulationResult {
  std::vector<double> t;
  MatrixXd rows;                      // one row per output time: P (3), lambda (n), u (m), P_r_dot (3)
  std::vector<double> e_lambda, e_p;  // eq. (20) and (27) at each row
  std::vector<double> distance;       // the reference field's distance at each row
  std::string end = "completed";      // completed | failed | collided
  std::string message;
  double t_final = 0.0;
  long steps = 0, rhs_evals = 0, jac_evals = 0, jac_rhs_evals = 0, error_test_fails = 0, nonlinear_iterations = 0;
  long barrier_events = 0;
  double wall_seconds = 0.0;
  double max_abs_q = 0.0;          // max |Q_i| over rows and controls
  double max_abs_q_bounded = 0.0;  // max |Q_i| over rows and bounded controls: eq. (45) needs K >= this
  double barrier_gain = 0.0;       // K used for the report (given, or chosen)
  bool barrier_condition_held = true;
  double min_clearance;  // to the obstacles (+inf without)
};

SimulationResult simulate(const VehicleModel& model, const ReferenceField& field, const ShapeList& obstacles,
                          const Vector3d& position, const VectorXd& local_state, const VectorXd& control,
                          const ControllerSettings& controller, const SimulationSettings& simulation);

// Q(P, lambda, u) of eq. (14) (no barrier), for tests and diagnostics.
VectorXd attractor_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                        const Vector3d& p, const VectorXd& lam, const VectorXd& u);

// The whole right-hand side of (P, lambda, u) and its Jacobian (held: per control 0 free, +-1 held at a
// bound; empty: all free), for tests and diagnostics.
VectorXd vva_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                  const VectorXd& y, const std::vector<int>& held = {});
MatrixXd vva_jacobian(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                      const VectorXd& y, const std::vector<int>& held = {});

}  // namespace hpfvva
