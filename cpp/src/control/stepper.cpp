#include "hpfvva/control/stepper.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "hpfvva/errors.hpp"
#include "hpfvva/numerics/sundials.hpp"

namespace hpfvva {

const char* to_string(SimulationEnd e) {
  switch (e) {
    case SimulationEnd::completed:
      return "completed";
    case SimulationEnd::failed:
      return "failed";
    case SimulationEnd::collided:
      return "collided";
    case SimulationEnd::left_world:
      return "left_world";
    case SimulationEnd::diverged:
      return "diverged";
  }
  return "failed";
}

namespace {
using Clock = std::chrono::steady_clock;

int cvode_rhs(double t, N_Vector yv, N_Vector ydot, void* data) {
  const auto* sys = static_cast<const VvaSystem*>(data);
  double* d = N_VGetArrayPointer(ydot);
  sys->rhs(t, N_VGetArrayPointer(yv), d);
  for (int k = 0; k < sys->dim(); ++k)
    if (!std::isfinite(d[k])) return 1;  // recoverable: CVODE retries with a smaller step
  return 0;
}

int cvode_jacobian(double t, N_Vector yv, N_Vector /*fy*/, SUNMatrix jac, void* data, N_Vector, N_Vector, N_Vector) {
  const auto* sys = static_cast<const VvaSystem*>(data);
  sys->jacobian(t, N_VGetArrayPointer(yv), SUNDenseMatrix_Data(jac));
  for (sunindextype k = 0; k < SUNDenseMatrix_LData(jac); ++k)
    if (!std::isfinite(SUNDenseMatrix_Data(jac)[k])) return 1;  // recoverable
  return 0;
}

int cvode_roots(double t, N_Vector yv, double* g, void* data) {
  static_cast<const VvaSystem*>(data)->roots(t, N_VGetArrayPointer(yv), g);
  return 0;
}

std::string where(double t, const double* y) {
  std::ostringstream s;
  s << "t = " << t << ", P = (" << y[0] << ", " << y[1] << ", " << y[2] << ")";
  return s.str();
}

void add_counters(void* mem, IntegratorStats& s) {
  long v = 0;
  CVodeGetNumSteps(mem, &v);
  s.steps += v;
  CVodeGetNumRhsEvals(mem, &v);
  s.rhs_evals += v;
  CVodeGetNumJacEvals(mem, &v);
  s.jac_evals += v;
  CVodeGetNumLinRhsEvals(mem, &v);
  s.jac_rhs_evals += v;
  CVodeGetNumErrTestFails(mem, &v);
  s.error_test_fails += v;
  CVodeGetNumNonlinSolvIters(mem, &v);
  s.nonlinear_iterations += v;
}
}  // namespace

struct Stepper::Cvode {
  ErrorCapture errors;
  SunContext sun;
  SerialVector y;
  SerialVector dense;  // CVodeGetDky's output
  IntegratorMemory<CVodeFree> mem;
  DenseMatrix a;
  LinearSolver ls;
  Cvode(int dim, bool compiled)
      : y(dim, sun),
        dense(dim, sun),
        mem(CVodeCreate(CV_BDF, sun)),
        a(dim, sun, compiled),
        ls(compiled ? dense_lu_solver(sun) : SUNLinSol_Dense(y, a, sun), "SUNLinSol_Dense") {}
};

Stepper::Stepper(std::shared_ptr<const VehicleModel> model, std::shared_ptr<const ReferenceField> field,
                 ShapeList obstacles, const Vector3d& position, const VectorXd& local_state, const VectorXd& control,
                 const ControllerSettings& c, const SimulationSettings& s)
    : model_(std::move(model)),
      field_(std::move(field)),
      obstacles_(std::move(obstacles)),
      controller_(c),
      sim_(s),
      rng_(s.noise_seed) {
  const auto t_wall = Clock::now();
  const VehicleModel& m = *model_;
  const int n = m.n_state(), mc = m.n_control(), dim = 3 + n + mc;
  if (local_state.size() != n) throw SettingError("local_state", "the local state has the wrong size");
  if (control.size() != mc) throw SettingError("control", "the control has the wrong size");
  if (!(s.t_end >= 1e-9)) throw SettingError("t_end", "must be at least 1e-9 (a shorter run is below CVODE's steps)");
  if (!(s.output_dt > 0.0)) throw SettingError("output_dt", "must be positive");
  if (!(s.rtol > 0.0)) throw SettingError("rtol", "must be positive");
  if (!(s.atol > 0.0)) throw SettingError("atol", "must be positive");
  if (c.feed_forward && !(c.feed_forward_window > 0.0)) throw SettingError("feed_forward_window", "must be positive");
  const double n_rows = s.t_end / s.output_dt;
  if (!(n_rows < 1e9))
    throw SettingError("output_dt",
                       "t_end / output_dt asks for more than 1e9 output rows (" + std::to_string(n_rows) + ")");
  system_ = std::make_unique<VvaSystem>(m, *field_, &obstacles_, controller_);
  system_->set_wind(sim_.wind.get());
  if (s.arrival_distance > 0.0) system_->set_arrival_distance(s.arrival_distance);
  if (!(s.max_speed > 0.0)) throw SettingError("max_speed", "must be positive");
  for (int a = 0; a < 3; ++a)
    if (!(s.world_lower[a] < s.world_upper[a])) throw SettingError("world", "the world box is empty");
  for (int a = 0; a < 3; ++a)
    if (!(position[a] >= s.world_lower[a] && position[a] <= s.world_upper[a]))
      throw SettingError("start", "the start lies outside the world's box");
  system_->set_limits(s.world_lower, s.world_upper, s.max_speed);
  const Barrier& barrier = system_->barrier();
  for (int i = 0; i < mc; ++i)
    if (control[i] < barrier.lower(i) || control[i] > barrier.upper(i))
      throw SettingError("control", "the initial control " + m.control_names()[i] + " lies outside its bounds");
  if (barrier.has_cone() && barrier.cone_value(control.data()) < 0.0)
    throw SettingError("control", "the initial roll and pitch tilt the vehicle beyond params.tilt_max");
  const auto reg0 = m.regularity(local_state);
  for (std::size_t k = 0; k < reg0.size(); ++k)
    if (!(reg0[k] > 0.0))
      throw SettingError("local_state", "the initial local state violates " + m.regularity_names()[k]);

  noisy_ = s.noise_std.size() == mc && s.noise_std.cwiseAbs().maxCoeff() > 0.0;
  noise_period_ = noisy_ ? 1.0 / s.noise_rate : std::numeric_limits<double>::infinity();
  draw_noise();
  res_.min_clearance = std::numeric_limits<double>::infinity();

  cv_ = std::make_unique<Cvode>(dim, s.compiled_kernels);
  double* yd = cv_->y.data();
  for (int k = 0; k < 3; ++k) yd[k] = position[k];
  for (int k = 0; k < n; ++k) yd[3 + k] = local_state[k];
  for (int k = 0; k < mc; ++k) yd[3 + n + k] = control[k];

  const long n_out = static_cast<long>(std::floor(n_rows + 1e-9));
  times_.reserve(static_cast<std::size_t>(n_out) + 2);
  for (long k = 0; k <= n_out; ++k) times_.push_back(k * s.output_dt);
  if (s.t_end - times_.back() > 1e-9 * s.t_end) times_.push_back(s.t_end);
  rows_.reserve(times_.size() * static_cast<std::size_t>(dim + 3));
  res_.t.reserve(times_.size());
  res_.e_p.reserve(times_.size());
  res_.e_lambda.reserve(times_.size());
  res_.distance.reserve(times_.size());
  res_.arrival_distance.reserve(times_.size());
  // A control that starts on its bound with the attractor pushing outward starts held.
  system_->barrier().start(yd + 3 + n, system_->rates(0.0, yd).q.data());
  record(0.0, yd);
  if (m.global_velocity(local_state).norm() > s.max_speed) {  // a root function that starts negative never crosses
    res_.end = SimulationEnd::diverged;
    std::ostringstream why;
    why << "speed above " << s.max_speed << " (max_speed_factor x the largest reference speed) at the start, "
        << where(0.0, yd);
    res_.message = why.str();
    ended_ = true;
  }
  if (!ended_ && s.arrival_distance > 0.0 && res_.arrival_distance.back() <= s.arrival_distance) {
    res_.arrived = true;  // stop_on_arrival, and already there
    ended_ = true;
  }

  void* mem = cv_->mem.get();
  sundials_check(N_VEnableFusedOps_Serial(cv_->y, SUNTRUE), "N_VEnableFusedOps_Serial");
  if (s.compiled_kernels) use_compiled_kernels(cv_->y);
  sundials_check(CVodeSetErrHandlerFn(mem, ErrorCapture::handler, &cv_->errors), "CVodeSetErrHandlerFn");
  sundials_check(CVodeInit(mem, cvode_rhs, 0.0, cv_->y), "CVodeInit");
  sundials_check(CVodeSetUserData(mem, system_.get()), "CVodeSetUserData");
  sundials_check(CVodeSStolerances(mem, s.rtol, s.atol), "CVodeSStolerances");
  sundials_check(CVodeSetLinearSolver(mem, cv_->ls, cv_->a), "CVodeSetLinearSolver");
  if (s.exact_jacobian) sundials_check(CVodeSetJacFn(mem, cvode_jacobian), "CVodeSetJacFn");
  if (s.max_steps < 1) throw SettingError("max_steps", "must be at least 1");
  sundials_check(CVodeSetMaxNumSteps(mem, s.max_steps), "CVodeSetMaxNumSteps");
  if (!(s.max_step >= 0.0)) throw SettingError("max_step", "must not be negative");
  const double h_max = s.max_step > 0.0 ? s.max_step : (obstacles_.empty() ? 0.0 : s.output_dt);
  if (h_max > 0.0) sundials_check(CVodeSetMaxStep(mem, h_max), "CVodeSetMaxStep");
  if (system_->n_roots() > 0) {
    sundials_check(CVodeRootInit(mem, system_->n_roots(), cvode_roots), "CVodeRootInit");
    sundials_check(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
  }
  wall_ += std::chrono::duration<double>(Clock::now() - t_wall).count();
}

Stepper::~Stepper() = default;

void Stepper::draw_noise() {
  VectorXd& noise = system_->noise();
  for (int i = 0; i < noise.size(); ++i) noise[i] = noisy_ ? sim_.noise_std[i] * normal_(rng_) : 0.0;
}

void Stepper::reseed(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
  draw_noise();
  reinit();
}

void Stepper::reinit(bool retest) {
  // Q may jump here (noise, field, wind): test every held control's Q again before the integration restarts.
  // (At a barrier root the switch just made is the located one: no retest.)
  if (retest) {
    const int n = system_->n();
    double* yd = cv_->y.data();
    system_->barrier().restart(yd + 3 + n, system_->rates(t_, yd).q.data());
  }
  add_counters(cv_->mem.get(), done_);
  ++done_.reinits;
  sundials_check(CVodeReInit(cv_->mem.get(), t_, cv_->y), "CVodeReInit");
}

void Stepper::set_field(std::shared_ptr<const ReferenceField> field) {
  field_ = std::move(field);
  system_->set_field(*field_);
  if (!ended_) reinit();
}

VectorXd Stepper::state() const {
  if (truncated_) {  // ended by end_at: where the run ended, not where the integrator got to
    const int dim = system_->dim(), width = dim + 3;
    return Eigen::Map<const VectorXd>(rows_.data() + (res_.t.size() - 1) * width, dim);
  }
  return Eigen::Map<const VectorXd>(cv_->y.data(), system_->dim());
}

bool Stepper::end_at(double t, SimulationEnd end, const std::string& message) {
  const bool was_running = !ended_;
  const std::size_t width = static_cast<std::size_t>(system_->dim() + 3);
  std::size_t keep = res_.t.size();
  while (keep > 1 && res_.t[keep - 1] > t + 1e-12 * std::max(1.0, t)) --keep;
  const std::size_t m = static_cast<std::size_t>(system_->m());
  rows_.resize(keep * width);
  if (noisy_) noise_rows_.resize(keep * m);
  if (sim_.wind) wind_rows_.resize(keep * 3);
  ref_rows_.resize(keep * 3);
  for (auto* v : {&res_.t, &res_.e_p, &res_.e_lambda, &res_.distance, &res_.arrival_distance}) v->resize(keep);
  res_.end = end;
  res_.message = message;
  res_.arrived = false;
  ended_ = true;
  truncated_ = true;
  return was_running;
}

MatrixXd Stepper::positions_from(std::size_t from) const {
  const std::size_t width = static_cast<std::size_t>(system_->dim() + 3);
  const std::size_t n = from < res_.t.size() ? res_.t.size() - from : 0;
  MatrixXd out(static_cast<Eigen::Index>(n), 3);
  for (std::size_t r = 0; r < n; ++r)
    for (int k = 0; k < 3; ++k) out(static_cast<Eigen::Index>(r), k) = rows_[(from + r) * width + k];
  return out;
}

std::vector<double> Stepper::times_from(std::size_t from) const {
  return from < res_.t.size() ? std::vector<double>(res_.t.begin() + static_cast<long>(from), res_.t.end())
                              : std::vector<double>{};
}

void Stepper::record(double t, const double* y) {
  const AttractorRates r = system_->rates(t, y);
  const int dim = system_->dim();
  rows_.insert(rows_.end(), y, y + dim);
  rows_.insert(rows_.end(), r.ground.data(), r.ground.data() + 3);  // the ground velocity asked for
  if (sim_.wind) wind_rows_.insert(wind_rows_.end(), r.wind.data(), r.wind.data() + 3);
  const Vector3d field_velocity = field_->velocity(Eigen::Map<const Vector3d>(y));
  ref_rows_.insert(ref_rows_.end(), field_velocity.data(), field_velocity.data() + 3);
  if (noisy_) noise_rows_.insert(noise_rows_.end(), system_->noise().data(), system_->noise().data() + system_->m());
  res_.t.push_back(t);
  res_.e_p.push_back((r.ground - r.g - r.drift).squaredNorm());  // eq. (27), on the ground velocity G + w
  res_.e_lambda.push_back((r.lam_r - r.f).squaredNorm());       // eq. (20)
  res_.distance.push_back(field_->distance(Eigen::Map<const Vector3d>(y)));
  res_.arrival_distance.push_back(field_->arrival_distance(Eigen::Map<const Vector3d>(y)));
  min_distance_ = std::min(min_distance_, res_.arrival_distance.back());
  const Barrier& b = system_->barrier();
  for (int i = 0; i < system_->m(); ++i) res_.barrier.max_abs_q = std::max(res_.barrier.max_abs_q, std::abs(r.q[i]));
  for (int i : b.bounded()) res_.barrier.max_abs_q_bounded = std::max(res_.barrier.max_abs_q_bounded, std::abs(r.q[i]));
  if (res_.t.size() > 1 && (b.held_inward(r.q.data()) || b.cone_held_inward(y + 3 + system_->n(), r.q.data())))
    res_.barrier.held_inward_seconds += t - res_.t[res_.t.size() - 2];
  if (!obstacles_.empty())
    res_.min_clearance = std::min(res_.min_clearance, signed_distance(obstacles_, {y[0], y[1], y[2]}));
}

bool Stepper::advance(double target) {
  if (ended_) return false;
  const auto t_wall = Clock::now();
  step_to(std::min(target, sim_.t_end));
  if (next_ >= times_.size()) ended_ = true;
  wall_ += std::chrono::duration<double>(Clock::now() - t_wall).count();
  return !ended_;
}

// One step at a time; output rows come from CVODE's interpolant of the step just taken (CVodeGetDky), which
// avoids stopping the integrator at every output time.
bool Stepper::step_to(double target) {
  void* mem = cv_->mem.get();
  double* yd = cv_->y.data();
  const int n = system_->n();
  while (next_ < times_.size() && t_ < target) {
    const double t_noise = segment_ * noise_period_;
    const double tstop = std::min({t_noise, sim_.t_end, target});
    sundials_check(CVodeSetStopTime(mem, tstop), "CVodeSetStopTime");
    const int flag = CVode(mem, tstop, cv_->y, &t_, CV_ONE_STEP);
    if (flag < 0) {
      res_.end = SimulationEnd::failed;
      res_.message = std::string("CVode failed (") + CVodeGetReturnFlagName(flag) +
                     (cv_->errors.last.empty() ? "" : ": " + cv_->errors.last) + ") at " + where(t_, yd);
      ended_ = true;
      return false;
    }
    while (next_ < times_.size() && times_[next_] <= t_ + 1e-12 * std::max(1.0, t_)) {
      sundials_check(CVodeGetDky(mem, std::min(times_[next_], t_), 0, cv_->dense), "CVodeGetDky");
      record(times_[next_], cv_->dense.data());
      ++next_;
    }
    if (over_budget()) return false;
    if (flag == CV_ROOT_RETURN) {
      std::vector<int> info(system_->n_roots(), 0);
      sundials_check(CVodeGetRootInfo(mem, info.data()), "CVodeGetRootInfo");
      bool stop = false;
      const auto names = system_->model().regularity_names();
      for (std::size_t r = 0; r < names.size(); ++r)
        if (info[system_->regularity_slot() + r]) {
          res_.end = SimulationEnd::failed;
          res_.message = "the model reached its singular set (" + names[r] + " violated) at " + where(t_, yd);
          stop = true;
        }
      if (system_->has_contact() && info[system_->contact_slot()]) {
        res_.end = SimulationEnd::collided;
        const Vec3 p{yd[0], yd[1], yd[2]};
        double nearest = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < obstacles_.size(); ++k) {
          const double d = obstacles_[k]->signed_distance(p);
          if (d < nearest) {
            nearest = d;
            res_.collided_obstacle = static_cast<int>(k);
          }
        }
        res_.message = "entered obstacle " + std::to_string(res_.collided_obstacle) + " at " + where(t_, yd);
        stop = true;
      }
      for (std::size_t l = 0; !stop && l < system_->limits().size(); ++l) {
        if (!info[system_->limit_slot() + static_cast<int>(l)]) continue;
        const VvaSystem::Limit& lim = system_->limits()[l];
        std::ostringstream why;
        if (lim.axis < 3) {
          res_.end = SimulationEnd::left_world;
          why << "left the world's box (" << "xyz"[lim.axis] << (lim.side > 0 ? " > " : " < ") << lim.value << ") at "
              << where(t_, yd);
        } else {
          res_.end = SimulationEnd::diverged;
          why << "speed above " << lim.value << " (max_speed_factor x the largest reference speed) at " << where(t_, yd);
        }
        res_.message = why.str();
        stop = true;
      }
      if (!stop && system_->arrival_slot() >= 0 && info[system_->arrival_slot()]) {
        res_.arrived = true;  // stop_on_arrival: a complete run that ends here
        stop = true;
      }
      if (stop) {
        if (res_.t.back() < t_) record(t_, yd);
        ended_ = true;
        return false;
      }
      Barrier& barrier = system_->barrier();
      barrier.switch_at(info.data(), yd + 3 + n, [&](const double*) { return system_->rates(t_, yd).q; });
      if (++res_.barrier.events > sim_.max_events) {
        res_.end = SimulationEnd::failed;
        res_.message = "the barrier switched more than " + std::to_string(sim_.max_events) + " times (chattering) by " +
                       where(t_, yd);
        ended_ = true;
        return false;
      }
      reinit(false);
      continue;
    }
    if (flag == CV_TSTOP_RETURN && noisy_ && t_noise <= sim_.t_end &&
        std::abs(t_ - t_noise) <= 1e-12 * std::max(1.0, t_)) {
      ++segment_;
      draw_noise();
      reinit();
    }
  }
  return true;
}

// The run's step budget (SimulationSettings::max_steps): reached, or, once a tenth of it is spent, more than
// kHopeless times it needed at the rate so far to reach t_end (a run's first seconds are often its busiest: the
// quick start's rate there is 1.6 times its average). Either ends the run failed, with the estimate and where.
bool Stepper::over_budget() {
  if (next_ >= times_.size()) return false;  // the last row is written: the run is done, whatever it took
  long nst = 0;
  sundials_check(CVodeGetNumSteps(cv_->mem.get(), &nst), "CVodeGetNumSteps");
  const long taken = done_.steps + nst;
  const long budget = sim_.max_steps;
  if (taken < budget / 10 || !(t_ > 0.0)) return false;
  const double needed = static_cast<double>(taken) * (sim_.t_end / t_);
  constexpr double kHopeless = 4.0;
  if (taken < budget && needed <= kHopeless * static_cast<double>(budget)) return false;
  std::ostringstream why;
  why.precision(3);
  if (taken >= budget)
    why << "the integration used its budget of " << budget << " CVODE steps ([simulation] max_steps) by t = " << t_
        << " s of t_end = " << sim_.t_end << " s (at that rate the run would need about " << needed << ")";
  else
    why << "the integration would need about " << needed << " CVODE steps to reach t_end = " << sim_.t_end
        << " s at its rate so far (" << taken << " steps for the first " << t_ << " s), more than " << kHopeless
        << " times its budget of " << budget << " ([simulation] max_steps)";
  why << ", at " << where(t_, cv_->y.data());
  res_.end = SimulationEnd::failed;
  res_.message = why.str();
  if (res_.t.back() < t_) record(t_, cv_->y.data());
  ended_ = true;
  return true;
}

SimulationResult Stepper::result() const {
  SimulationResult out = res_;
  out.t_final = res_.t.back();
  out.integrator = done_;
  add_counters(cv_->mem.get(), out.integrator);
  out.integrator.wall_seconds = wall_;
  const int width = system_->dim() + 3;
  const auto nrows = static_cast<Eigen::Index>(res_.t.size());
  out.rows = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(rows_.data(),
                                                                                                      nrows, width);
  if (noisy_)
    out.noise = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        noise_rows_.data(), nrows, system_->m());
  if (sim_.wind)
    out.wind = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
        wind_rows_.data(), nrows, 3);
  out.reference = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      ref_rows_.data(), nrows, 3);
  const Barrier& b = system_->barrier();
  out.barrier.switches = b.switches();
  out.barrier.gain_given = controller_.barrier_gain > 0.0;
  if (b.active()) {
    out.barrier.gain = Barrier::chosen_gain(controller_.barrier_gain, res_.barrier.max_abs_q_bounded);
    out.barrier.condition_held = out.barrier.gain >= res_.barrier.max_abs_q_bounded;
  }
  b.clamp(out.rows, 3 + system_->n());  // never report a state that left its bounds by rounding
  return out;
}

SimulationResult simulate(std::shared_ptr<const VehicleModel> model, std::shared_ptr<const ReferenceField> field,
                          const ShapeList& obstacles, const Vector3d& position, const VectorXd& local_state,
                          const VectorXd& control, const ControllerSettings& controller,
                          const SimulationSettings& simulation) {
  Stepper stepper(std::move(model), std::move(field), obstacles, position, local_state, control, controller,
                  simulation);
  stepper.advance(simulation.t_end);
  return stepper.result();
}

SimulationResult simulate(const VehicleModel& model, const ReferenceField& field, const ShapeList& obstacles,
                          const Vector3d& position, const VectorXd& local_state, const VectorXd& control,
                          const ControllerSettings& controller, const SimulationSettings& simulation) {
  auto no_delete = [](const void*) {};
  return simulate(std::shared_ptr<const VehicleModel>(&model, no_delete),
                  std::shared_ptr<const ReferenceField>(&field, no_delete), obstacles, position, local_state, control,
                  controller, simulation);
}

}  // namespace hpfvva
