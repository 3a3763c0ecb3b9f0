// Eq. (14) as a discrete-time controller (contract v3, "Plants"; issue 28): the call a flight stack's offboard loop
// makes. step(t, P, lambda, dt) reads the plant's measured state and returns the command u for the next dt; u is
// held inside and follows eq. (13), u' = Q (eq. 14), by forward Euler over the command period. The barrier is the
// anti-windup: a control that reaches a bound of its box is held there until Q points back into the box, and a
// command outside the tilt cone (a multirotor) is scaled onto it and held until Q points back in. With
// measured_lambda_rate, eq. (14)'s lambda' is the measured one: the difference quotient of the measured lambda,
// filtered to first order over filter_periods command periods. With lead_time, eq. (14) is taken at the state
// predicted lead_time ahead (that filtered rate carries lambda forward, the mean of G carries P).
#pragma once
#include <vector>

#include "hpfvva/control/vva.hpp"

namespace hpfvva {

class SampledController {
 public:
  // The model, field and wind must outlive the controller (the field may be replaced: set_field).
  SampledController(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& settings,
                    const VectorXd& u0, const WindField* wind = nullptr);
  static constexpr double kFilterPeriods = 4.0;
  VectorXd step(double t, const Vector3d& position, const VectorXd& local_state, double dt);
  void set_field(const ReferenceField& field);
  const VectorXd& control() const { return u_; }
  // Per control: 0 free, +1 held at u_max, -1 at u_min; and whether the tilt cone holds the command.
  const std::vector<int>& held() const { return held_; }
  bool cone_held() const { return cone_held_; }
  long switches() const { return switches_; }
  double max_abs_q_bounded() const { return max_abs_q_bounded_; }
  double held_inward_seconds() const { return held_inward_seconds_; }

 private:
  const VehicleModel* model_;
  ControllerSettings settings_, core_;  // core_: the settings eq. (14)'s rate is taken with (see step)
  const WindField* wind_;
  std::unique_ptr<VvaSystem> system_;
  VectorXd u_, u_min_, u_max_, last_lambda_, lambda_rate_, lead_last_, lead_rate_;
  std::vector<int> held_;
  bool cone_held_ = false, has_last_ = false, has_lead_last_ = false;
  long switches_ = 0;
  double max_abs_q_bounded_ = 0.0, held_inward_seconds_ = 0.0;
};

}  // namespace hpfvva
