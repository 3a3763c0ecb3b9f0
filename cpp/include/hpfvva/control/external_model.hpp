// A two-stage model of eq. (5) that a user wrote (contract v3, "Models a user writes"; issue 30): G, F and the
// derivatives eq. (10)-(14) and the Jacobian of the VVA's right-hand side need, generated as C by CasADi's code
// generator from the user's symbolic G and F, compiled into a shared library (python/hpfvva/user_models.py) and
// loaded here. The library exports two CasADi functions, `<prefix>_eval(lambda, u, p) -> (G, F, J_lambda, J_u)` and
// `<prefix>_second(lambda, u, p, d, e) -> (h_g, f_lambda, h_ul, h_uu)` (SecondOrderTerms), every output dense.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "hpfvva/control/models.hpp"

namespace hpfvva {

class ExternalModel : public VehicleModel {
 public:
  // Throws std::runtime_error naming the library and what is wrong (not found, a symbol missing, the sizes of the
  // generated functions other than the names say).
  // speed_index: the state that is the vehicle's speed (-1: none); rests: whether it can fly at speed 0 (false for a
  // fixed wing: the default turn_speed is then 0, as for the built-in); stall_speed, loiter_radius: params.v_min and
  // params.loiter_radius as the built-in fixed wings read them.
  ExternalModel(const std::string& library, const std::string& prefix, const std::string& name,
                std::vector<std::string> states, std::vector<std::string> controls, std::vector<double> params,
                int speed_index = -1, bool rests = true, double stall_speed = 0.0, double loiter_radius = 0.0);
  ~ExternalModel() override;
  ExternalModel(const ExternalModel&) = delete;
  ExternalModel& operator=(const ExternalModel&) = delete;

  std::string name() const override { return name_; }
  std::vector<std::string> state_names() const override { return states_; }
  std::vector<std::string> control_names() const override { return controls_; }
  Vector3d global_velocity(const VectorXd& local_state) const override;
  VectorXd local_dynamics(const VectorXd& local_state, const VectorXd& control) const override;
  MatrixXd state_jacobian(const VectorXd& local_state) const override;
  MatrixXd actuation_jacobian(const VectorXd& local_state, const VectorXd& control) const override;
  void evaluate(const double* local_state, const double* control, ModelEvaluation& out) const override;
  void second_order(const double* local_state, const double* control, const double* d, const double* e,
                    SecondOrderTerms& out) const override;
  int speed_index() const override { return speed_index_; }
  std::vector<int> regularity_states() const override {
    return rests_ || speed_index_ < 0 ? std::vector<int>{} : std::vector<int>{speed_index_};
  }
  std::vector<double> regularity(const VectorXd& lam) const override {
    return rests_ || speed_index_ < 0 ? std::vector<double>{} : std::vector<double>{lam[speed_index_]};
  }
  std::vector<std::string> regularity_names() const override {
    return rests_ || speed_index_ < 0 ? std::vector<std::string>{}
                                      : std::vector<std::string>{states_[static_cast<std::size_t>(speed_index_)] + " > 0"};
  }

 private:
  struct Function;  // one generated CasADi function: its entry point and work sizes
  void call(const Function& fn, const double* const* args, double* const* res) const;
  std::string library_, name_;
  std::vector<std::string> states_, controls_;
  std::vector<double> params_;
  int speed_index_ = -1;
  bool rests_ = true;
  void* handle_ = nullptr;
  std::unique_ptr<Function> eval_, second_;
};

}  // namespace hpfvva
