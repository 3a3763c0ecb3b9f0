#include "hpfvva/control/sampled.hpp"

#include <cmath>
#include <limits>

#include "hpfvva/errors.hpp"

namespace hpfvva {

SampledController::SampledController(const VehicleModel& model, const ReferenceField& field,
                                     const ControllerSettings& settings, const VectorXd& u0, const WindField* wind)
    : model_(&model), settings_(settings), core_(settings), wind_(wind), u_(u0) {
  const int m = model.n_control();
  if (u0.size() != m) throw SettingError("control", "the initial control has the wrong size");
  if (!(settings.lead_time >= 0.0) || !std::isfinite(settings.lead_time))
    throw SettingError("lead_time", "must be a finite number >= 0");
  constexpr double inf = std::numeric_limits<double>::infinity();
  u_min_ = settings.u_min.size() ? settings.u_min : VectorXd::Constant(m, -inf);
  u_max_ = settings.u_max.size() ? settings.u_max : VectorXd::Constant(m, inf);
  if (u_min_.size() != m || u_max_.size() != m) throw SettingError("u_min", "the bounds must have one entry per control");
  // Eq. (14)'s rate is taken with every control free (the hold is decided here, per command period) and with the
  // model's own lambda': a measured one is put in its place in step().
  core_.u_min.resize(0);
  core_.u_max.resize(0);
  core_.measured_lambda_rate = false;
  system_ = std::make_unique<VvaSystem>(model, field, nullptr, core_);
  // A drag model's F with a measured lambda' needs no wind: the measurement has it.
  system_->set_wind(settings.measured_lambda_rate && model.airspeed_drag() ? nullptr : wind);
  held_.assign(static_cast<std::size_t>(m), 0);
}

void SampledController::set_field(const ReferenceField& field) {
  auto next = std::make_unique<VvaSystem>(*model_, field, nullptr, core_);
  next->set_wind(settings_.measured_lambda_rate && model_->airspeed_drag() ? nullptr : wind_);
  system_ = std::move(next);
}

VectorXd SampledController::step(double t, const Vector3d& position, const VectorXd& local_state, double dt) {
  const int n = model_->n_state(), m = model_->n_control();
  if (!(dt > 0.0) || !std::isfinite(dt)) throw SettingError("rate", "the command period must be positive");
  if (local_state.size() != n) throw std::invalid_argument("SampledController::step: local_state has the wrong size");
  const double alpha = 1.0 / (kFilterPeriods + 1.0);  // the first-order filter of the difference quotients
  // lead_time: a predictor in front of the controller. It reads the state predicted lead seconds ahead,
  // lambda + lead r and P + lead (G(lambda) + G(lambda + lead r)) / 2, with r the measured lambda's difference
  // quotient filtered as above (0 at the first command), so that the command the plant realises late is the one
  // for where the vehicle will be (docs/plants.md, "Lead"). Everything below (the measured lambda' too) is taken
  // on the predicted state.
  Vector3d p = position;
  VectorXd lam = local_state;
  const double lead = settings_.lead_time;
  if (lead > 0.0) {
    if (lead_rate_.size() == 0) lead_rate_ = VectorXd::Zero(n);
    if (has_lead_last_) lead_rate_ += alpha * ((local_state - lead_last_) / dt - lead_rate_);
    lead_last_ = local_state;
    has_lead_last_ = true;
    ModelEvaluation now, ahead;
    model_->evaluate(local_state.data(), u_.data(), now);
    lam = local_state + lead * lead_rate_;
    model_->evaluate(lam.data(), u_.data(), ahead);
    p = position + 0.5 * lead * (now.g + ahead.g);
  }
  VectorXd y(3 + n + m);
  y << p, lam, u_;
  VectorXd q = system_->rates(t, y.data()).q;  // eq. (14)
  if (settings_.measured_lambda_rate) {
    if (has_last_) {
      const VectorXd raw = (lam - last_lambda_) / dt;
      lambda_rate_ = lambda_rate_.size() ? VectorXd(lambda_rate_ + alpha * (raw - lambda_rate_)) : raw;
      ModelEvaluation e;
      model_->evaluate(lam.data(), u_.data(), e);
      q += system_->control_gain().asDiagonal() * (e.ju.transpose() * (e.f - lambda_rate_));  // eq. (14), measured
    }
    last_lambda_ = lam;
    has_last_ = true;
  }
  for (int i = 0; i < m; ++i)
    if (std::isfinite(u_min_[i]) || std::isfinite(u_max_[i]))
      max_abs_q_bounded_ = std::max(max_abs_q_bounded_, std::abs(q[i]) / system_->control_gain()[i]);
  // Eq. (15)-(18) per period: a held control whose Q points into the box is released; a free one that reaches a
  // bound is put on it and held.
  for (int i = 0; i < m; ++i) {
    if ((held_[i] > 0 && q[i] < 0.0) || (held_[i] < 0 && q[i] > 0.0)) {
      held_[i] = 0;
      ++switches_;
    }
  }
  VectorXd u = u_;
  for (int i = 0; i < m; ++i) {
    if (held_[i] != 0) continue;
    u[i] += q[i] * dt;
    if (u[i] >= u_max_[i]) {
      u[i] = u_max_[i];
      held_[i] = 1;
      ++switches_;
    } else if (u[i] <= u_min_[i]) {
      u[i] = u_min_[i];
      held_[i] = -1;
      ++switches_;
    }
  }
  bool inward = false;
  for (int i = 0; i < m; ++i) inward = inward || held_[i] * q[i] < 0.0;  // never, if the release above is right
  if (inward) held_inward_seconds_ += dt;
  const Barrier& cone = system_->barrier();  // the model's tilt cone, if it has one
  if (cone.has_cone()) {
    const bool outside = cone.cone_value(u.data()) < 0.0;
    if (outside) cone.onto_cone(u.data());
    if (outside != cone_held_) {
      cone_held_ = outside;
      ++switches_;
    }
  }
  u_ = u;
  return u_;
}

}  // namespace hpfvva
