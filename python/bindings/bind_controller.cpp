#include <pybind11/eigen.h>

#include "hpfvva/controller.hpp"
#include "pybind.hpp"

namespace hpfvva_py {
using namespace hpfvva;

void bind_controller(py::module_& m) {
  py::class_<ReferenceField, std::shared_ptr<ReferenceField>>(m, "ReferenceField")
      .def("velocity", &ReferenceField::velocity, py::arg("position"))
      .def("distance", &ReferenceField::distance, py::arg("position"))
      .def_property_readonly("kind", &ReferenceField::kind)
      .def_readonly("speed", &ReferenceField::speed);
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
           py::arg("altitude"), py::arg("altitude_gain"));
  py::class_<UniformField, ReferenceField, std::shared_ptr<UniformField>>(m, "UniformField")
      .def(py::init<Vector3d>(), py::arg("velocity"));

  py::class_<ControllerSettings>(m, "ControllerSettings")
      .def(py::init<>())
      .def_readwrite("k_u", &ControllerSettings::k_u)
      .def_readwrite("k_lambda", &ControllerSettings::k_lambda)
      .def_readwrite("u_min", &ControllerSettings::u_min)
      .def_readwrite("u_max", &ControllerSettings::u_max)
      .def_readwrite("barrier_gain", &ControllerSettings::barrier_gain)
      .def_readwrite("frozen_local_reference", &ControllerSettings::frozen_local_reference)
      .def_readwrite("local_reference", &ControllerSettings::local_reference);
  py::class_<SimulationSettings>(m, "SimulationSettings")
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
      .def_readwrite("compiled_kernels", &SimulationSettings::compiled_kernels)
      .def_readwrite("exact_jacobian", &SimulationSettings::exact_jacobian);
  py::class_<SimulationResult>(m, "SimulationResult")
      .def_readonly("t", &SimulationResult::t)
      .def_readonly("rows", &SimulationResult::rows)
      .def_readonly("e_lambda", &SimulationResult::e_lambda)
      .def_readonly("e_p", &SimulationResult::e_p)
      .def_readonly("distance", &SimulationResult::distance)
      .def_readonly("end", &SimulationResult::end)
      .def_readonly("message", &SimulationResult::message)
      .def_readonly("t_final", &SimulationResult::t_final)
      .def_readonly("steps", &SimulationResult::steps)
      .def_readonly("rhs_evals", &SimulationResult::rhs_evals)
      .def_readonly("jac_evals", &SimulationResult::jac_evals)
      .def_readonly("jac_rhs_evals", &SimulationResult::jac_rhs_evals)
      .def_readonly("error_test_fails", &SimulationResult::error_test_fails)
      .def_readonly("nonlinear_iterations", &SimulationResult::nonlinear_iterations)
      .def_readonly("barrier_events", &SimulationResult::barrier_events)
      .def_readonly("wall_seconds", &SimulationResult::wall_seconds)
      .def_readonly("max_abs_q", &SimulationResult::max_abs_q)
      .def_readonly("max_abs_q_bounded", &SimulationResult::max_abs_q_bounded)
      .def_readonly("barrier_gain", &SimulationResult::barrier_gain)
      .def_readonly("barrier_condition_held", &SimulationResult::barrier_condition_held)
      .def_readonly("min_clearance", &SimulationResult::min_clearance);

  m.def(
      "simulate",
      [](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field,
         const std::vector<std::shared_ptr<Shape>>& obstacles, const Vector3d& p, const VectorXd& lam,
         const VectorXd& u, const ControllerSettings& c, const SimulationSettings& s) {
        ShapeList list(obstacles.begin(), obstacles.end());
        py::gil_scoped_release release;
        return simulate(*model, *field, list, p, lam, u, c, s);
      },
      py::arg("model"), py::arg("field"), py::arg("obstacles"), py::arg("position"), py::arg("local_state"),
      py::arg("control"), py::arg("controller"), py::arg("simulation"),
      "Integrate the VVA system of eq. (14)-(18) with CVODE; rows hold P, lambda, u, P_r_dot.");
  m.def(
      "attractor_rate",
      [](std::shared_ptr<VehicleModel> model, std::shared_ptr<ReferenceField> field, const ControllerSettings& c,
         const Vector3d& p, const VectorXd& lam,
         const VectorXd& u) { return attractor_rate(*model, *field, c, p, lam, u); },
      py::arg("model"), py::arg("field"), py::arg("controller"), py::arg("position"), py::arg("local_state"),
      py::arg("control"), "Q(P, lambda, u) of eq. (14), without the barrier.");
}

}  // namespace hpfvva_py
