#include "hpfvva/control/sampled.hpp"
#include "hpfvva/control/stepper.hpp"
#include "pybind.hpp"

namespace hpfvva_py {
using namespace hpfvva;

namespace {
// A field evaluated at N points (N x 3): one core call per array.
template <class F>
py::array_t<double> over_points(PointArray pts, int cols, F&& f) {
  if (pts.ndim() != 2 || pts.shape(1) != 3) throw std::invalid_argument("points must be an N x 3 array");
  const auto n = pts.shape(0);
  py::array_t<double> out =
      cols == 1 ? py::array_t<double>(n) : py::array_t<double>({n, static_cast<py::ssize_t>(cols)});
  auto p = pts.unchecked<2>();
  double* o = out.mutable_data();
  {
    py::gil_scoped_release release;
    for (py::ssize_t i = 0; i < n; ++i) f(Vector3d(p(i, 0), p(i, 1), p(i, 2)), o + i * cols);
  }
  return out;
}
}  // namespace

// The reference fields P_r_dot(P), each vectorised over arrays of points.
void bind_fields(py::module_& m) {
  py::class_<ReferenceField, std::shared_ptr<ReferenceField>>(m, "ReferenceField")
      .def("velocity", &ReferenceField::velocity, py::arg("position"))
      .def("distance", &ReferenceField::distance, py::arg("position"))
      .def("arrival_distance", &ReferenceField::arrival_distance, py::arg("position"),
           "To the target point or path (a loiter's distance() is to its circle).")
      .def(
          "velocities",
          [](const ReferenceField& f, PointArray pts) {
            return over_points(pts, 3, [&](const Vector3d& p, double* o) {
              const Vector3d v = f.velocity(p);
              o[0] = v[0], o[1] = v[1], o[2] = v[2];
            });
          },
          py::arg("points"), "P_r_dot at N points (N x 3).")
      .def(
          "distances",
          [](const ReferenceField& f, PointArray pts) {
            return over_points(pts, 1, [&](const Vector3d& p, double* o) { o[0] = f.distance(p); });
          },
          py::arg("points"), "The run status's distance at N points.")
      .def_property_readonly("kind", &ReferenceField::kind)
      .def_readonly("speed", &ReferenceField::speed)
      .def("__repr__", [](const ReferenceField& f) {
        return "<ReferenceField " + f.kind() + ", speed " + std::to_string(f.speed) + ">";
      });
  py::class_<AttractorField, ReferenceField, std::shared_ptr<AttractorField>>(m, "AttractorField")
      .def(py::init<Vector3d, double, double>(), py::arg("target"), py::arg("speed"), py::arg("slow_radius"));
  py::class_<LineField, ReferenceField, std::shared_ptr<LineField>>(m, "LineField")
      .def(py::init<Vector3d, Vector3d, double, double, double>(), py::arg("point"), py::arg("direction"),
           py::arg("speed"), py::arg("approach_angle"), py::arg("gain"));
  py::class_<OrbitField, ReferenceField, std::shared_ptr<OrbitField>>(m, "OrbitField")
      .def(py::init<double, double, double, double, double, bool, double, double, double>(), py::arg("cx"),
           py::arg("cy"), py::arg("radius"), py::arg("altitude"), py::arg("speed"), py::arg("clockwise"),
           py::arg("approach_angle"), py::arg("gain"), py::arg("altitude_gain"));
  py::class_<SpiralField, ReferenceField, std::shared_ptr<SpiralField>>(m, "SpiralField")
      .def(py::init<double, double, double, double, double, double>(), py::arg("cx"), py::arg("cy"),
           py::arg("altitude"), py::arg("spacing"), py::arg("speed"), py::arg("altitude_gain"));
  py::class_<HarmonicReference, ReferenceField, std::shared_ptr<HarmonicReference>>(m, "HarmonicReference")
      .def(py::init([](std::shared_ptr<HarmonicField> f, Vector3d goal, double goal_radius, double speed, double slow,
                       double alt, double kz) {
             return std::make_shared<HarmonicReference>(f, goal, goal_radius, speed, slow, alt, kz);
           }),
           py::arg("field"), py::arg("goal"), py::arg("goal_radius"), py::arg("speed"), py::arg("slow_radius"),
           py::arg("altitude"), py::arg("altitude_gain"))
      .def(
          "fly_airspeed", [](HarmonicReference& r, std::shared_ptr<WindField> w) { r.fly_airspeed(w); },
          py::arg("wind"),
          "The drift field's reference: speed is the airspeed, the ground velocity the wind triangle's.")
      .def("limit_acceleration", &HarmonicReference::limit_acceleration, py::arg("max_acceleration"),
           "[field] max_acceleration: cap the speed so that the streamline's turns, and braking to them, ask for at "
           "most this acceleration (0: no cap).")
      .def_property_readonly("max_acceleration", &HarmonicReference::max_acceleration)
      .def("acceleration_speed", &HarmonicReference::acceleration_speed, py::arg("p"),
           "The speed cap of max_acceleration at p (inf without one).")
      .def("curvature", &HarmonicReference::curvature, py::arg("p"),
           "The curvature of the field's streamline through p (-1 where the field has no direction).")
      .def_property_readonly("wind",
                             [](const HarmonicReference& r) { return std::const_pointer_cast<WindField>(r.wind_); });
  py::class_<LoiterField, ReferenceField, std::shared_ptr<LoiterField>>(m, "LoiterField")
      .def(py::init([](std::shared_ptr<ReferenceField> inner, Vector3d goal, double radius, double speed,
                       double blend_radius, bool planar, bool feed_forward) {
             return std::make_shared<LoiterField>(inner, goal, radius, speed, blend_radius, planar, feed_forward);
           }),
           py::arg("inner"), py::arg("goal"), py::arg("radius"), py::arg("loiter_speed"), py::arg("blend_radius"),
           py::arg("planar"), py::arg("feed_forward") = true)
      .def_readonly("radius", &LoiterField::radius_)
      .def_readonly("feed_forward", &LoiterField::feed_forward_)
      .def("feed_forward_weight", &LoiterField::feed_forward_weight, py::arg("p"),
           "The weight of the feed-forward term the loiter asks for at P (1 on the circle, 0 beyond 2 R_b).");
  py::class_<UniformField, ReferenceField, std::shared_ptr<UniformField>>(m, "UniformField")
      .def(py::init<Vector3d>(), py::arg("velocity"));
}

// The settings structs (defaults: the C++ constructors) and the nested results.
void bind_settings_and_results(py::module_& m) {
  py::class_<ControllerSettings>(m, "ControllerSettings", "Defaults are the C++ constructor's.")
      .def(py::init<>())
      .def_readwrite("k_u", &ControllerSettings::k_u)
      .def_readwrite("k_lambda", &ControllerSettings::k_lambda)
      .def_readwrite("u_min", &ControllerSettings::u_min)
      .def_readwrite("u_max", &ControllerSettings::u_max)
      .def_readwrite("barrier_gain", &ControllerSettings::barrier_gain)
      .def_readwrite("feed_forward", &ControllerSettings::feed_forward)
      .def_readwrite("feed_forward_window", &ControllerSettings::feed_forward_window)
      .def_readwrite("frozen_local_reference", &ControllerSettings::frozen_local_reference)
      .def_readwrite("local_reference", &ControllerSettings::local_reference)
      .def_readwrite("wind_compensation", &ControllerSettings::wind_compensation)
      .def_readwrite("measured_lambda_rate", &ControllerSettings::measured_lambda_rate,
                     "[controller] lambda_rate = \"measured\": eq. (14) with the plant's lambda'")
      .def_readwrite("u_scale", &ControllerSettings::u_scale,
                     "[controller] u_scale: eq. (14)'s K_u on the controls in these units (K_u S^2); empty: all 1")
      .def_readwrite("lambda_scale", &ControllerSettings::lambda_scale,
                     "[controller] lambda_scale: eq. (10)'s K_lambda on the local states in these units (K_lambda L^2)")
      .def_readwrite("lead_time", &ControllerSettings::lead_time,
                     "[controller] lead_time: the sampled controller's eq. (14) at the state predicted this far ahead")
      .def_readwrite("turn_speed", &ControllerSettings::turn_speed);
  py::class_<SimulationSettings>(m, "SimulationSettings", "Defaults are the C++ constructor's.")
      .def(py::init<>())
      .def_readwrite("t_end", &SimulationSettings::t_end)
      .def_readwrite("output_dt", &SimulationSettings::output_dt)
      .def_readwrite("rtol", &SimulationSettings::rtol)
      .def_readwrite("atol", &SimulationSettings::atol)
      .def_readwrite("noise_std", &SimulationSettings::noise_std)
      .def_readwrite("noise_seed", &SimulationSettings::noise_seed)
      .def_readwrite("noise_rate", &SimulationSettings::noise_rate)
      .def_readwrite("max_steps", &SimulationSettings::max_steps)
      .def_readwrite("max_events", &SimulationSettings::max_events)
      .def_readwrite("max_step", &SimulationSettings::max_step)
      .def_readwrite("compiled_kernels", &SimulationSettings::compiled_kernels)
      .def_readwrite("exact_jacobian", &SimulationSettings::exact_jacobian)
      .def_readwrite("arrival_distance", &SimulationSettings::arrival_distance)
      .def_readwrite("world_lower", &SimulationSettings::world_lower)
      .def_readwrite("world_upper", &SimulationSettings::world_upper)
      .def_readwrite("max_speed", &SimulationSettings::max_speed)
      .def_property(
          "wind", [](const SimulationSettings& s) { return std::const_pointer_cast<WindField>(s.wind); },
          [](SimulationSettings& s, std::shared_ptr<WindField> w) { s.wind = std::move(w); },
          "The air the vehicle flies in (None: still air).");

  py::enum_<SimulationEnd>(m, "SimulationEnd")
      .value("completed", SimulationEnd::completed)
      .value("failed", SimulationEnd::failed)
      .value("collided", SimulationEnd::collided)
      .value("left_world", SimulationEnd::left_world)
      .value("diverged", SimulationEnd::diverged);
  py::class_<IntegratorStats>(m, "IntegratorStats")
      .def_readonly("steps", &IntegratorStats::steps)
      .def_readonly("rhs_evals", &IntegratorStats::rhs_evals)
      .def_readonly("jac_evals", &IntegratorStats::jac_evals)
      .def_readonly("jac_rhs_evals", &IntegratorStats::jac_rhs_evals)
      .def_readonly("error_test_fails", &IntegratorStats::error_test_fails)
      .def_readonly("nonlinear_iterations", &IntegratorStats::nonlinear_iterations)
      .def_readonly("reinits", &IntegratorStats::reinits)
      .def_readonly("wall_seconds", &IntegratorStats::wall_seconds);
  py::class_<BarrierReport>(m, "BarrierReport")
      .def_readonly("events", &BarrierReport::events)
      .def_readonly("max_abs_q", &BarrierReport::max_abs_q)
      .def_readonly("max_abs_q_bounded", &BarrierReport::max_abs_q_bounded)
      .def_readonly("gain", &BarrierReport::gain)
      .def_readonly("condition_held", &BarrierReport::condition_held)
      .def_readonly("switches", &BarrierReport::switches)
      .def_readonly("held_inward_seconds", &BarrierReport::held_inward_seconds)
      .def_readonly("gain_given", &BarrierReport::gain_given);
  py::class_<SimulationResult>(m, "SimulationResult")
      .def_readonly("t", &SimulationResult::t)
      .def_readonly("rows", &SimulationResult::rows)
      .def_readonly("noise", &SimulationResult::noise,
                    "With noise: n at each row (the actuators get u + n); else 0 x 0.")
      .def_readonly("wind", &SimulationResult::wind, "With wind: w(P, t) at each row, gusts included; else 0 x 0.")
      .def_readonly("reference", &SimulationResult::reference,
                    "The field's P_r_dot(P) at each row (before wind compensation and the stall floor).")
      .def_readonly("e_lambda", &SimulationResult::e_lambda)
      .def_readonly("e_p", &SimulationResult::e_p)
      .def_readonly("distance", &SimulationResult::distance)
      .def_readonly("arrival_distance", &SimulationResult::arrival_distance)
      .def_readonly("end", &SimulationResult::end)
      .def_readonly("message", &SimulationResult::message)
      .def_readonly("t_final", &SimulationResult::t_final)
      .def_readonly("arrived", &SimulationResult::arrived)
      .def_readonly("integrator", &SimulationResult::integrator)
      .def_readonly("barrier", &SimulationResult::barrier)
      .def_readonly("min_clearance", &SimulationResult::min_clearance)
      .def_readonly("collided_obstacle", &SimulationResult::collided_obstacle)
      .def("__repr__", [](const SimulationResult& r) {
        return std::string("<SimulationResult ") + to_string(r.end) + ", t_final " + std::to_string(r.t_final) + ", " +
               std::to_string(r.t.size()) + " rows>";
      });
}

// The RAII CVODE stepper, simulate() and the right-hand side for tests and diagnostics.
void bind_integration(py::module_& m) {
  py::class_<Stepper>(m, "Stepper", "An RAII CVODE integration of the VVA system, advanced in time by the caller.")
      .def(py::init([](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field,
                       const std::vector<std::shared_ptr<Shape>>& obstacles, const Vector3d& p, const VectorXd& lam,
                       const VectorXd& u, const ControllerSettings& c, const SimulationSettings& s) {
             ShapeList list(obstacles.begin(), obstacles.end());
             return std::make_unique<Stepper>(model, field, std::move(list), p, lam, u, c, s);
           }),
           py::arg("model"), py::arg("field"), py::arg("obstacles"), py::arg("position"), py::arg("local_state"),
           py::arg("control"), py::arg("controller"), py::arg("simulation"))
      .def(
          "advance",
          [](Stepper& s, double t) {
            py::gil_scoped_release release;
            return s.advance(t);
          },
          py::arg("t"), "Integrate to min(t, t_end); False once the run has ended.")
      .def(
          "set_field", [](Stepper& s, std::shared_ptr<ReferenceField> f) { s.set_field(f); }, py::arg("field"),
          "A new reference field from now on (the integrator restarts from the current state).")
      .def("reseed", &Stepper::reseed, py::arg("seed"))
      .def_property_readonly("time", &Stepper::time)
      .def_property_readonly("min_distance", &Stepper::min_distance)
      .def_property_readonly("ended", &Stepper::ended)
      .def_property_readonly("end", &Stepper::end, "How the run ended (completed while it is still going).")
      .def_property_readonly("state", &Stepper::state)
      .def("end_at", &Stepper::end_at, py::arg("t"), py::arg("end"), py::arg("message"),
           "End the run at t (rows after it dropped) with this end and message; whether it was still going.")
      .def_property_readonly("n_rows", &Stepper::n_rows)
      .def("positions_from", &Stepper::positions_from, py::arg("start"), "Positions (N x 3) of rows from `start` on.")
      .def("times_from", &Stepper::times_from, py::arg("start"))
      .def("result", &Stepper::result);

  m.def(
      "simulate",
      [](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field,
         const std::vector<std::shared_ptr<Shape>>& obstacles, const Vector3d& p, const VectorXd& lam,
         const VectorXd& u, const ControllerSettings& c, const SimulationSettings& s) {
        ShapeList list(obstacles.begin(), obstacles.end());
        py::gil_scoped_release release;
        return simulate(model, field, list, p, lam, u, c, s);
      },
      py::arg("model"), py::arg("field"), py::arg("obstacles"), py::arg("position"), py::arg("local_state"),
      py::arg("control"), py::arg("controller"), py::arg("simulation"),
      "Integrate the VVA system of eq. (14)-(18) with CVODE to t_end; rows hold P, lambda, u, P_r_dot.");
  m.def(
      "default_turn_speed",
      [](std::shared_ptr<VehicleModel> model, double k_lambda) { return default_turn_speed(*model, k_lambda); },
      py::arg("model"), py::arg("k_lambda"),
      "The turn_speed a scenario gets when it gives none: 1.5 / K_lambda for a model that can rest, else 0.");
  m.attr("REST_TURN_GAIN") = kRestTurnGain;
  m.def(
      "attractor_rate",
      [](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field, const ControllerSettings& c,
         const Vector3d& p, const VectorXd& lam,
         const VectorXd& u) { return attractor_rate(*model, *field, c, p, lam, u); },
      py::arg("model"), py::arg("field"), py::arg("controller"), py::arg("position"), py::arg("local_state"),
      py::arg("control"), "Q(P, lambda, u) of eq. (14), without the barrier.");
  py::class_<SampledController>(m, "SampledController",
                                "Eq. (14) as a discrete-time controller: step(t, P, lambda, dt) -> u (the barrier "
                                "as anti-windup; contract v3, Plants).")
      .def(py::init([](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field,
                       const ControllerSettings& c, const VectorXd& u0, std::shared_ptr<WindField> wind) {
             return std::make_unique<SampledController>(*model, *field, c, u0, wind.get());
           }),
           py::arg("model"), py::arg("field"), py::arg("controller"), py::arg("u0"), py::arg("wind") = nullptr,
           py::keep_alive<1, 2>(), py::keep_alive<1, 3>(), py::keep_alive<1, 6>())
      .def(
          "step",
          [](SampledController& s, double t, const Vector3d& p, const VectorXd& lam, double dt) {
            return s.step(t, p, lam, dt);
          },
          py::arg("t"), py::arg("position"), py::arg("local_state"), py::arg("dt"),
          "The command for the next dt from the measured P and lambda.")
      .def(
          "set_field", [](SampledController& s, std::shared_ptr<ReferenceField> f) { s.set_field(*f); },
          py::arg("field"), py::keep_alive<1, 2>())
      .def_property_readonly("control", &SampledController::control)
      .def_property_readonly("held", &SampledController::held)
      .def_property_readonly("cone_held", &SampledController::cone_held)
      .def_property_readonly("switches", &SampledController::switches)
      .def_property_readonly("max_abs_q_bounded", &SampledController::max_abs_q_bounded)
      .def_property_readonly("held_inward_seconds", &SampledController::held_inward_seconds);
  m.def(
      "vva_rate",
      [](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field, const ControllerSettings& c,
         const VectorXd& y, const std::vector<int>& held, std::shared_ptr<WindField> wind,
         double t) { return vva_rate(*model, *field, c, y, held, wind.get(), t); },
      py::arg("model"), py::arg("field"), py::arg("controller"), py::arg("y"), py::arg("held") = std::vector<int>{},
      py::arg("wind") = nullptr, py::arg("t") = 0.0,
      "The right-hand side of (P, lambda, u) (held: per control 0 free, +-1 held at a bound).");
  m.def(
      "vva_jacobian",
      [](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field, const ControllerSettings& c,
         const VectorXd& y, const std::vector<int>& held, std::shared_ptr<WindField> wind,
         double t) { return vva_jacobian(*model, *field, c, y, held, wind.get(), t); },
      py::arg("model"), py::arg("field"), py::arg("controller"), py::arg("y"), py::arg("held") = std::vector<int>{},
      py::arg("wind") = nullptr, py::arg("t") = 0.0,
      "Its exact Jacobian (the field's own derivative by central differences).");
  m.attr("BARRIER_GAIN_MARGIN") = Barrier::kChosenGainMargin;
}

void bind_control(py::module_& m) {
  bind_fields(m);
  bind_settings_and_results(m);
  bind_integration(m);
}

}  // namespace hpfvva_py
