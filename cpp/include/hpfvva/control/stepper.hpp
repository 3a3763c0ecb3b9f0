// The VVA system integrated by SUNDIALS CVODE (BDF, Newton iterations, dense direct linear solver), owned by
// one RAII object that can be advanced to any time, given a new reference field (a replan) and re-seeded.
// simulate() is one Stepper advanced to t_end; several vehicles are several Steppers driven from one loop.
#pragma once
#include <cstdint>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "hpfvva/control/vva.hpp"

namespace hpfvva {

struct SimulationSettings {
  double t_end = 30.0;
  double output_dt = 0.01;
  double rtol = 1e-6;
  double atol = 1e-9;
  VectorXd noise_std;  // additive Gaussian control noise, one entry per control (empty: none)
  std::uint64_t noise_seed = 0;
  double noise_rate = 20.0;  // the noise is held constant over 1 / rate
  // The whole run's budget of CVODE steps. A run that reaches it, or that at its rate so far would need more than
  // 4 times it to reach t_end (tested once a tenth of it is spent), ends failed with the estimate and where.
  long max_steps = 10000000;
  // CVODE's largest step. 0: output_dt when there are obstacles (a step is checked for contact only at its ends,
  // so a longer one can fly through an obstacle thinner than the distance it covers), else none.
  double max_step = 0.0;
  long max_events = 200000;
  // Vector, matrix and LU kernels compiled with the core (true) or Debian's SUNDIALS ones (false: the
  // benchmark's baseline; the integration is the same up to rounding).
  bool compiled_kernels = true;
  // CVODE's Newton matrix from the exact Jacobian of the whole right-hand side (true) or from CVODE's
  // difference quotients (false: the default, measured 5-8% faster for the same Newton iterations).
  bool exact_jacobian = false;
  // stop_on_arrival: > 0 ends the run when the arrival distance (to the target point or path) falls to it.
  double arrival_distance = 0.0;
  // Run limits (contract v3): the run ends `left_world` when P leaves [world_lower, world_upper] (infinite
  // entries: no bound on that axis) and `diverged` when |G(lambda)| exceeds max_speed (inf: no ceiling).
  Vector3d world_lower = Vector3d::Constant(-std::numeric_limits<double>::infinity());
  Vector3d world_upper = Vector3d::Constant(std::numeric_limits<double>::infinity());
  double max_speed = std::numeric_limits<double>::infinity();
  // The air the vehicle flies in (contract v2, "Wind"; null: still air): P' = G(lambda) + w(P, t).
  std::shared_ptr<const WindField> wind;
  SimulationSettings() = default;
};

enum class SimulationEnd { completed, failed, collided, left_world, diverged };
const char* to_string(SimulationEnd e);

struct IntegratorStats {
  long steps = 0, rhs_evals = 0, jac_evals = 0, jac_rhs_evals = 0, error_test_fails = 0, nonlinear_iterations = 0;
  long reinits = 0;
  double wall_seconds = 0.0;
};
struct BarrierReport {
  long events = 0;
  double max_abs_q = 0.0;          // max |Q_i| over rows and controls
  double max_abs_q_bounded = 0.0;  // max |Q_i| over rows and bounded controls: eq. (45) needs K >= this
  double gain = 0.0;               // K used for the report (given, or chosen)
  bool condition_held = true;
  long switches = 0;                // holds and releases
  double held_inward_seconds = 0.0;  // output time with a control held while its Q pointed inward (0 when correct)
  bool gain_given = false;          // K from the settings (else chosen after the run: kChosenGainMargin x max |Q|)
};

struct SimulationResult {
  std::vector<double> t;
  MatrixXd rows;                         // one row per output time: P (3), lambda (n), u (m), P_r_dot (3)
  MatrixXd noise;                        // with noise: the additive control noise n at each row (u + n is applied)
  MatrixXd wind;                         // with wind: w(P, t) at each row, gusts included
  MatrixXd reference;                    // the field's P_r_dot(P) at each row (N x 3): the direction of -grad V, before
                                         // the wind compensation and the stall floor (rows' last 3 columns: the command)
  std::vector<double> e_lambda, e_p;     // eq. (20) and (27) at each row
  std::vector<double> distance;          // the reference field's distance at each row (a loiter: to its circle)
  std::vector<double> arrival_distance;  // to the target point or path at each row (arrival_time)
  SimulationEnd end = SimulationEnd::completed;
  std::string message;
  double t_final = 0.0;
  bool arrived = false;  // ended by arrival_distance
  IntegratorStats integrator;
  BarrierReport barrier;
  double min_clearance;  // to the obstacles (+inf without)
  int collided_obstacle = -1;  // collided with an obstacle: its index in the obstacle list (-1: none)
};

class Stepper {
 public:
  // Throws SettingError for inconsistent settings or a start on the model's singular set.
  Stepper(std::shared_ptr<const VehicleModel> model, std::shared_ptr<const ReferenceField> field, ShapeList obstacles,
          const Vector3d& position, const VectorXd& local_state, const VectorXd& control,
          const ControllerSettings& controller, const SimulationSettings& simulation);
  ~Stepper();
  Stepper(const Stepper&) = delete;
  Stepper& operator=(const Stepper&) = delete;

  // Integrate to min(t, t_end), recording every output row up to it. Returns false once the run has ended
  // (t_end reached, failed or collided); an ended run does not move.
  bool advance(double t);
  // A new reference field from now on (a replan): the integrator restarts from the current state.
  void set_field(std::shared_ptr<const ReferenceField> field);
  // End the run at time t <= time() (rows after t dropped), with this end and message: the flight loop's
  // collisions between vehicles, found on the output rows. Returns whether the run was still going.
  bool end_at(double t, SimulationEnd end, const std::string& message);
  // Output rows recorded so far, and the positions (N x 3) and times of rows from index `from` on.
  std::size_t n_rows() const { return res_.t.size(); }
  MatrixXd positions_from(std::size_t from) const;
  std::vector<double> times_from(std::size_t from) const;
  // A new noise stream from now on, drawn at once.
  void reseed(std::uint64_t seed);
  double time() const { return t_; }
  // The smallest arrival distance (to the target point or path) over the rows recorded so far.
  double min_distance() const { return min_distance_; }
  bool ended() const { return ended_; }
  SimulationEnd end() const { return res_.end; }
  VectorXd state() const;  // (P, lambda, u) now
  const ReferenceField& field() const { return *field_; }
  // The result so far: statistics and the barrier report up to date, held controls clamped exactly.
  SimulationResult result() const;

 private:
  void record(double t, const double* y);
  void draw_noise();
  void reinit(bool retest = true);
  bool step_to(double target);

  std::shared_ptr<const VehicleModel> model_;
  std::shared_ptr<const ReferenceField> field_;
  ShapeList obstacles_;
  ControllerSettings controller_;
  SimulationSettings sim_;
  std::unique_ptr<VvaSystem> system_;
  struct Cvode;  // the SUNDIALS objects (sundials.hpp's RAII owners)
  std::unique_ptr<Cvode> cv_;
  std::vector<double> times_;
  std::size_t next_ = 1;
  std::vector<double> rows_;        // row-major
  std::vector<double> noise_rows_;  // row-major, with noise only
  std::vector<double> wind_rows_;   // row-major, with wind only
  std::vector<double> ref_rows_;    // row-major: the field's P_r_dot at each row
  SimulationResult res_;
  bool over_budget();
  IntegratorStats done_;  // counters of the integrator instances before the last reinit
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  bool noisy_ = false;
  double noise_period_;
  long segment_ = 1;
  double t_ = 0.0;
  bool ended_ = false;
  bool truncated_ = false;
  double wall_ = 0.0;
  double min_distance_ = std::numeric_limits<double>::infinity();
};

SimulationResult simulate(const VehicleModel& model, const ReferenceField& field, const ShapeList& obstacles,
                          const Vector3d& position, const VectorXd& local_state, const VectorXd& control,
                          const ControllerSettings& controller, const SimulationSettings& simulation);
// The same, sharing ownership (what the bindings and the multi-vehicle loop hold).
SimulationResult simulate(std::shared_ptr<const VehicleModel> model, std::shared_ptr<const ReferenceField> field,
                          const ShapeList& obstacles, const Vector3d& position, const VectorXd& local_state,
                          const VectorXd& control, const ControllerSettings& controller,
                          const SimulationSettings& simulation);

}  // namespace hpfvva
