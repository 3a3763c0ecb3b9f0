// Models and the VVA controller: exact Jacobians, propositions 1 and 2, the barrier, singular sets.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "disk_world.hpp"
#include "hpfvva/control/sampled.hpp"
#include "hpfvva/control/stepper.hpp"
#include "hpfvva/errors.hpp"
#include "hpfvva/planner/planner.hpp"

using namespace hpfvva;

namespace {
std::vector<std::shared_ptr<const VehicleModel>> all_models() {
  ModelParams under;
  under.actuation = MatrixXd(3, 2);
  under.actuation << 1, 0, 0, 1, 0, 1;  // eq. (59)
  return {make_model("fixed_wing", {}), make_model("fixed_wing_aero", {}), make_model("spherical", {}),
          make_model("spherical", under)};
}
}  // namespace

TEST(Models, JacobiansMatchFiniteDifferences) {
  // Both ways a model gives its Jacobians: state_jacobian / actuation_jacobian, and the one-pass
  // evaluate() of the integrator's right-hand side (compile-time-sized AutoDiff), against central
  // differences of G and F; evaluate()'s G and F against global_velocity and local_dynamics.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> ang(-1.2, 1.2), spd(0.3, 3.0), ctl(-2.0, 2.0);
  for (const auto& model : all_models()) {
    const int n = model->n_state(), m = model->n_control();
    for (int trial = 0; trial < 20; ++trial) {
      VectorXd lam(n), u(m);
      lam << spd(rng), ang(rng), ang(rng);
      for (int i = 0; i < m; ++i) u[i] = ctl(rng);
      ModelEvaluation e;
      model->evaluate(lam.data(), u.data(), e);
      EXPECT_LT((e.g - model->global_velocity(lam)).norm(), 1e-14 * (1.0 + e.g.norm())) << model->name();
      EXPECT_LT((e.f - model->local_dynamics(lam, u)).norm(), 1e-14 * (1.0 + e.f.norm())) << model->name();
      const MatrixXd jl = model->state_jacobian(lam), ju = model->actuation_jacobian(lam, u);
      const double h = 1e-6;
      for (int j = 0; j < n; ++j) {
        VectorXd a = lam, b = lam;
        a[j] += h;
        b[j] -= h;
        const Vector3d fd = (model->global_velocity(a) - model->global_velocity(b)) / (2 * h);
        EXPECT_LT((fd - jl.col(j)).norm(), 1e-7 * (1.0 + fd.norm())) << model->name() << " J_lambda col " << j;
        EXPECT_LT((fd - e.jl.col(j)).norm(), 1e-7 * (1.0 + fd.norm())) << model->name() << " one-pass J_lambda " << j;
      }
      for (int j = 0; j < m; ++j) {
        VectorXd a = u, b = u;
        a[j] += h;
        b[j] -= h;
        const VectorXd fd = (model->local_dynamics(lam, a) - model->local_dynamics(lam, b)) / (2 * h);
        EXPECT_LT((fd - ju.col(j)).norm(), 1e-7 * (1.0 + fd.norm())) << model->name() << " J_u col " << j;
        EXPECT_LT((fd - e.ju.col(j)).norm(), 1e-7 * (1.0 + fd.norm())) << model->name() << " one-pass J_u " << j;
      }
    }
  }
}

TEST(Controller, WholeRightHandSideJacobianMatchesFiniteDifferences) {
  // The Newton matrix's Jacobian (nested AutoDiff for G and F, differences only inside the field) against
  // central differences of the whole right-hand side, for every model, every kind of field, free and held
  // controls, and the frozen local reference of proposition 1.
  const PlanResult planned = plan_disk_world();
  ASSERT_EQ(planned.status, PlanStatus::reached);
  std::vector<std::shared_ptr<ReferenceField>> fields = {
      std::make_shared<AttractorField>(Vector3d(2, 2, 2), 1.0, 1.0),
      std::make_shared<LineField>(Vector3d(0, 2, 2), Vector3d(1, 0, 0), 1.0, M_PI / 3, 1.0),
      std::make_shared<OrbitField>(1.0, 2.0, 1.5, 1.0, 1.2, false, M_PI / 3, 1.0, 0.5),
      std::make_shared<SpiralField>(1.0, 2.0, 1.5, 0.8, 1.0, 0.5),
      std::make_shared<HarmonicReference>(planned.field, Vector3d(5.5, 2, 0), 0.2, 1.0, 0.5, 1.0, 1.0)};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ang(-1.2, 1.2), spd(0.3, 3.0), ctl(-2.0, 2.0), pos(0.6, 2.4);
  int checked = 0;
  for (const auto& model : all_models()) {
    const int n = model->n_state(), m = model->n_control(), dim = 3 + n + m;
    for (const auto& field : fields) {
      for (int trial = 0; trial < 5; ++trial) {
        ControllerSettings c;
        c.k_u = 3.0;
        c.k_lambda = 1.5;
        c.feed_forward = trial == 4;  // the feed-forward term (its own derivatives by differences)
        if (trial == 3) {
          c.frozen_local_reference = true;
          c.local_reference = VectorXd::Constant(n, 0.2);
        }
        VectorXd y(dim);
        y << pos(rng) * 2.0, pos(rng), pos(rng), spd(rng), ang(rng), ang(rng), VectorXd::Zero(m);
        for (int i = 0; i < m; ++i) y[3 + n + i] = ctl(rng);
        if (std::hypot(y[0] - 3.0, y[1] - 2.05) < 1.1) y[1] = 0.63;  // off the disk, and off grid lines (kinks)
        std::vector<int> held(m, 0);
        if (trial == 2) held[0] = +1;
        const MatrixXd jac = vva_jacobian(*model, *field, c, y, held);
        for (int j = 0; j < dim; ++j) {
          const double h = 1e-6 * std::max(1.0, std::abs(y[j]));
          VectorXd a = y, b = y;
          a[j] += h;
          b[j] -= h;
          const VectorXd fd = (vva_rate(*model, *field, c, a, held) - vva_rate(*model, *field, c, b, held)) / (2 * h);
          EXPECT_LT((fd - jac.col(j)).norm(), (trial == 4 ? 2e-4 : 2e-6) * (1.0 + fd.norm()))
              << model->name() << " " << field->kind() << " trial " << trial << " column " << j;
          ++checked;
        }
        if (held[0] != 0) EXPECT_EQ(jac.row(3 + n).cwiseAbs().maxCoeff(), 0.0);  // u_1' = 0 while held
      }
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Controller, StallFloorNeverAsksForLessThanTheStallSpeed) {
  // Contract v2, "Outcomes": for a vehicle with params.v_min, the reference the controller receives has at
  // least v_min along the heading, whatever the field asks (here a uniform reference in every direction,
  // ahead, aside and straight behind), and a reference behind becomes a level turn.
  ModelParams p;
  p.scalars["v_min"] = 0.4;
  const auto fw = make_model("fixed_wing", p);
  EXPECT_EQ(fw->stall_speed(), 0.4);
  EXPECT_EQ(make_model("spherical", {})->stall_speed(), 0.0);
  ModelParams bad;
  bad.scalars["v_min"] = -1.0;
  EXPECT_THROW(make_model("fixed_wing", bad), SettingError);
  for (double angle = -M_PI; angle <= M_PI + 1e-9; angle += M_PI / 8) {
    for (double magnitude : {0.0, 0.1, 1.0}) {
      const UniformField field(Vector3d(magnitude * std::cos(angle), magnitude * std::sin(angle), 0.0));
      ControllerSettings c;
      VvaSystem sys(*fw, field, nullptr, c);
      const Vector3d g(0.7, 0.0, 0.0);  // flying along +x, level
      const Vector3d pr = sys.reference(Vector3d::Zero(), g);
      EXPECT_GE(pr[0], 0.4 - 1e-12) << angle << " " << magnitude;
      EXPECT_NEAR(pr[2], 0.0, 1e-12);
      if (magnitude > 0 && std::cos(angle) < 0) {
        // behind: the level part turns at the reference's whole magnitude, towards its side (right if dead behind)
        EXPECT_NEAR(std::abs(pr[1]), magnitude, 1e-9) << angle;
        const double side = std::abs(std::sin(angle)) < 1e-9 ? -1.0 : std::copysign(1.0, std::sin(angle));
        EXPECT_EQ(std::copysign(1.0, pr[1]), side) << angle;
      } else if (magnitude * std::cos(angle) >= 0.4) {
        EXPECT_LT((pr - field.v_).norm(), 1e-12);  // enough ahead: unchanged
      }
    }
  }
}

TEST(Controller, LoiterDistancesAreToTheCircleAndToTheGoal) {
  auto inner = std::make_shared<AttractorField>(Vector3d(1.0, 2.0, 3.0), 1.0, 1.0);
  const LoiterField loiter(inner, Vector3d(1.0, 2.0, 3.0), 0.5, 0.3, 1.0, false);
  EXPECT_NEAR(loiter.distance({1.0, 2.5, 3.0}), 0.0, 1e-12);
  EXPECT_NEAR(loiter.arrival_distance({1.0, 2.5, 3.0}), 0.5, 1e-12);
  EXPECT_NEAR(loiter.distance({1.0, 2.0, 3.0}), 0.5, 1e-12);
  EXPECT_NEAR(loiter.distance({4.0, 2.0, 7.0}), std::hypot(2.5, 4.0), 1e-12);
  // beyond twice the blend radius the inner field unchanged; on the circle the loiter's tangent at its speed
  EXPECT_LT((loiter.velocity({5.0, 2.0, 3.0}) - inner->velocity({5.0, 2.0, 3.0})).norm(), 1e-15);
  const Vector3d on = loiter.velocity({1.5, 2.0, 3.0});
  EXPECT_NEAR(on[0], 0.0, 1e-12);
  EXPECT_NEAR(on[1], 0.3, 1e-12);  // counter-clockwise
}

TEST(Models, PrintedJacobianErratumIsNotReproduced) {
  // docs/paper.md, pitfall 1: eq. (55) prints J_lambda(2,2) = -v sin(gamma) cos(psi); the derivative of
  // v cos(gamma) sin(psi) in gamma is -v sin(gamma) sin(psi).
  const auto fw = make_model("fixed_wing", {});
  VectorXd lam(3);
  lam << 2.0, 0.4, 0.9;
  EXPECT_NEAR(fw->state_jacobian(lam)(1, 1), -2.0 * std::sin(0.4) * std::sin(0.9), 1e-14);
  EXPECT_THROW(make_model("glider", {}), std::invalid_argument);
  ModelParams bad;
  bad.actuation = MatrixXd::Ones(2, 4);
  EXPECT_THROW(make_model("spherical", bad), std::invalid_argument);
  ModelParams unknown;
  unknown.scalars["wingspan"] = 3.0;
  EXPECT_THROW(make_model("fixed_wing", unknown), std::invalid_argument);
}

TEST(Controller, Proposition2ZeroErrorsStayZero) {
  // Fixed wing on the line y = z = 2 at the commanded speed, trimmed (F_N = M g): P_e(0) = lambda_e(0) = 0.
  const auto fw = make_model("fixed_wing", {});
  LineField line({0, 2, 2}, {1, 0, 0}, 1.0, M_PI / 3, 1.0);
  ControllerSettings c;
  c.k_u = 1.0;
  c.k_lambda = 2.0;
  SimulationSettings s;
  s.t_end = 40.0;
  s.output_dt = 0.1;
  VectorXd lam(3), u(3);
  lam << 1.0, 0.0, 0.0;
  u << 0.0, 9.81, 0.0;
  const auto r = simulate(*fw, line, {}, {0, 2, 2}, lam, u, c, s);
  ASSERT_EQ(r.end, SimulationEnd::completed) << r.message;
  double worst_e = 0.0, worst_d = 0.0;
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    worst_e = std::max({worst_e, r.e_p[i], r.e_lambda[i]});
    worst_d = std::max(worst_d, r.distance[i]);
  }
  EXPECT_LT(worst_e, 1e-24);
  EXPECT_LT(worst_d, 1e-12);
  EXPECT_NEAR(r.rows(r.rows.rows() - 1, 0), 40.0, 1e-9);
}

TEST(Controller, Proposition1DecayBoundAtFrozenReference) {
  // Fully actuated spherical model (eq. 57), lambda_r_dot frozen: E_lambda(t) <= exp(-2 K_u eta t) E_lambda(0),
  // eta the smallest eigenvalue of J_u J_u^T = B B^T (eq. 36-37).
  const auto sph = make_model("spherical", {});
  UniformField uniform({0.3, 0.1, -0.2});
  ControllerSettings c;
  c.k_u = 0.7;
  c.frozen_local_reference = true;
  c.local_reference = (VectorXd(3) << 0.5, -0.3, 0.2).finished();
  SimulationSettings s;
  s.t_end = 8.0;
  s.output_dt = 0.05;
  s.rtol = 1e-10;
  s.atol = 1e-13;
  VectorXd lam(3), u(6);
  lam << 0.4, 1.0, 0.3;
  u << 0.8, -0.5, 0.3, -0.9, 0.6, 0.1;
  const auto r = simulate(*sph, uniform, {}, {0, 0, 0}, lam, u, c, s);
  ASSERT_EQ(r.end, SimulationEnd::completed) << r.message;
  VectorXd lam0(3);
  lam0 << 0.4, 1.0, 0.3;
  const MatrixXd b = sph->actuation_jacobian(lam0, u);
  const double eta = Eigen::SelfAdjointEigenSolver<MatrixXd>(b * b.transpose()).eigenvalues().minCoeff();
  ASSERT_GT(eta, 0.0);
  for (std::size_t i = 0; i < r.t.size(); ++i) {
    const double bound = std::exp(-2.0 * c.k_u * eta * r.t[i]) * r.e_lambda[0];
    EXPECT_LE(r.e_lambda[i], bound * (1.0 + 1e-6) + 1e-18) << "t = " << r.t[i];
  }
  // ...and the bound is not vacuous: the error does decay by orders of magnitude.
  EXPECT_LT(r.e_lambda.back(), 1e-4 * r.e_lambda.front());
}

TEST(Controller, BarrierKeepsControlsInsideTheBox) {
  const auto sph = make_model("spherical", {});
  AttractorField target({2, 2, 2}, 1.0, 1.0);
  ControllerSettings c;
  c.k_u = 2.0;
  c.k_lambda = 2.0;
  c.u_min = VectorXd::Constant(6, -0.4);
  c.u_max = VectorXd::Constant(6, 0.4);
  SimulationSettings s;
  s.t_end = 30.0;
  s.output_dt = 0.01;
  VectorXd lam(3);
  lam << 0.0, M_PI / 2, M_PI / 2;
  const auto r = simulate(*sph, target, {}, {0, 0, 0}, lam, VectorXd::Zero(6), c, s);
  ASSERT_EQ(r.end, SimulationEnd::completed) << r.message;
  EXPECT_GT(r.barrier.events, 0);
  const auto u = r.rows.middleCols(6, 6);
  EXPECT_LE(u.maxCoeff(), 0.4);
  EXPECT_GE(u.minCoeff(), -0.4);
  EXPECT_NEAR(u.cwiseAbs().maxCoeff(), 0.4, 1e-12);  // the bound was reached, and held
  EXPECT_TRUE(r.barrier.condition_held);
  EXPECT_LT(r.distance.back(), 0.05);
}

TEST(Barrier, RestartReleasesAHeldControlWhoseQTurnedInward) {
  // Q can jump at a restart of the integrator (a noise step, a replan); a held control's root function mode * Q
  // then starts negative and never crosses zero, so the restart itself must test it (eq. 15-18).
  Barrier b(VectorXd::Constant(2, -1.0), VectorXd::Constant(2, 1.0));
  double u[2] = {1.0, -1.0};
  const double out[2] = {0.5, -0.5};  // both push outward: both held
  b.start(u, out);
  EXPECT_EQ(b.mode(0), +1);
  EXPECT_EQ(b.mode(1), -1);
  EXPECT_EQ(b.switches(), 2);
  EXPECT_FALSE(b.held_inward(out));
  const double turned[2] = {-0.2, -0.5};  // u0's Q now points inward
  EXPECT_TRUE(b.held_inward(turned));
  EXPECT_EQ(b.restart(u, turned), 1);
  EXPECT_EQ(b.mode(0), 0);
  EXPECT_EQ(b.mode(1), -1);
  EXPECT_FALSE(b.held_inward(turned));
  EXPECT_EQ(b.switches(), 3);
  const double back[2] = {0.3, -0.5};  // u0 still on its bound, pushed outward again: held again
  EXPECT_EQ(b.restart(u, back), 1);
  EXPECT_EQ(b.mode(0), +1);
}

TEST(Controller, NoiseStepsNeverLeaveAControlHeldInward) {
  // The spherical vehicle on the bounded attractor with control noise: at every noise step Q jumps; the
  // held-inward time over the run is 0 and the controls stay inside the box.
  const auto sph = make_model("spherical", {});
  AttractorField target({2, 2, 2}, 1.0, 1.0);
  ControllerSettings c;
  c.k_u = 2.0;
  c.k_lambda = 2.0;
  c.u_min = VectorXd::Constant(6, -0.4);
  c.u_max = VectorXd::Constant(6, 0.4);
  SimulationSettings s;
  s.t_end = 20.0;
  s.output_dt = 0.01;
  s.noise_std = VectorXd::Constant(6, 0.3);
  s.noise_seed = 71;
  VectorXd lam(3);
  lam << 0.0, M_PI / 2, M_PI / 2;
  const auto r = simulate(*sph, target, {}, {0, 0, 0}, lam, VectorXd::Zero(6), c, s);
  ASSERT_EQ(r.end, SimulationEnd::completed) << r.message;
  EXPECT_GT(r.barrier.switches, 0);
  EXPECT_EQ(r.barrier.held_inward_seconds, 0.0);
  const auto u = r.rows.middleCols(6, 6);
  EXPECT_LE(u.maxCoeff(), 0.4);
  EXPECT_GE(u.minCoeff(), -0.4);
}

TEST(Controller, LeavingTheWorldAndTheSpeedCeilingEndTheRunWhereCrossed) {
  const auto sph = make_model("spherical", {});
  AttractorField target({20, 0, 0}, 1.0, 1.0);
  ControllerSettings c;
  c.k_u = 4.0;
  c.k_lambda = 4.0;
  SimulationSettings s;
  s.t_end = 30.0;
  s.world_upper = Vector3d(5.0, 10.0, 10.0);
  VectorXd lam(3);
  lam << 0.1, M_PI / 2, 0.0;
  auto r = simulate(*sph, target, {}, {0, 0, 0}, lam, VectorXd::Zero(6), c, s);
  ASSERT_EQ(r.end, SimulationEnd::left_world) << r.message;
  EXPECT_NEAR(r.rows(r.rows.rows() - 1, 0), 5.0, 1e-6);
  EXPECT_NE(r.message.find("x > 5"), std::string::npos) << r.message;
  s.world_upper = Vector3d::Constant(std::numeric_limits<double>::infinity());
  s.max_speed = 0.6;
  r = simulate(*sph, target, {}, {0, 0, 0}, lam, VectorXd::Zero(6), c, s);
  ASSERT_EQ(r.end, SimulationEnd::diverged) << r.message;
  EXPECT_NEAR(r.rows(r.rows.rows() - 1, 3), 0.6, 1e-6);  // v, the speed state, at the ceiling
}

TEST(Controller, ASteadyFlightDoesNotStepOverAThinObstacle) {
  // A straight line at constant speed lets CVODE take steps of seconds; contact is a root of the signed
  // distance, seen only where it changes sign between the ends of a step. With obstacles the step is at most
  // output_dt, so a wall 0.2 thick at speed 1 is entered, not jumped.
  const auto sph = make_model("spherical", {});
  LineField line({0, 0, 0}, {1, 0, 0}, 1.0, M_PI / 3, 1.0);
  ControllerSettings c;
  SimulationSettings s;
  s.t_end = 20.0;
  s.output_dt = 0.05;
  ShapeList wall{std::make_shared<BoxShape>(3, Vec3{6.0, -1.0, -1.0}, Vec3{6.2, 1.0, 1.0})};
  VectorXd lam(3);
  lam << 1.0, M_PI / 2, 0.0;
  const auto r = simulate(*sph, line, wall, {0, 0, 0}, lam, VectorXd::Zero(6), c, s);
  ASSERT_EQ(r.end, SimulationEnd::collided) << r.message;
  EXPECT_EQ(r.collided_obstacle, 0);
  EXPECT_NEAR(r.rows(r.rows.rows() - 1, 0), 6.0, 1e-6);
}

TEST(Controller, SingularSetEndsTheRunWithWhere) {
  // Fixed wing braking hard with a sluggish controller: v reaches 0, where eq. (6) divides by zero.
  const auto fw = make_model("fixed_wing", {});
  LineField line({0, 0, 0}, {1, 0, 0}, 1.0, M_PI / 3, 1.0);
  ControllerSettings c;
  c.k_u = 1e-3;
  SimulationSettings s;
  s.t_end = 5.0;
  VectorXd lam(3), u(3);
  lam << 0.5, 0.0, 0.0;
  u << -10.0, 9.81, 0.0;
  const auto r = simulate(*fw, line, {}, {0, 0, 0}, lam, u, c, s);
  EXPECT_EQ(r.end, SimulationEnd::failed);
  EXPECT_NE(r.message.find("v > 0"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find("t = "), std::string::npos);
  EXPECT_NEAR(r.t_final, 0.05, 1e-3);
  for (Eigen::Index i = 0; i < r.rows.size(); ++i) EXPECT_TRUE(std::isfinite(r.rows.data()[i]));
  lam[0] = 0.0;
  EXPECT_THROW(simulate(*fw, line, {}, {0, 0, 0}, lam, u, c, s), std::invalid_argument);
}

TEST(Controller, TurnSpeedJacobianMatchesFiniteDifferences) {
  // [controller] turn_speed: eq. (10)'s angle columns at the lifted speed sqrt(v^2 + turn_speed^2). The
  // Newton matrix against central differences of the whole right-hand side, near rest, through it (spherical:
  // v = 0 and backwards) and at speed, for every model and field.
  const PlanResult planned = plan_disk_world();
  ASSERT_EQ(planned.status, PlanStatus::reached);
  std::vector<std::shared_ptr<ReferenceField>> fields = {
      std::make_shared<AttractorField>(Vector3d(2, 2, 2), 1.0, 1.0),
      std::make_shared<OrbitField>(1.0, 2.0, 1.5, 1.0, 1.2, false, M_PI / 3, 1.0, 0.5),
      std::make_shared<HarmonicReference>(planned.field, Vector3d(5.5, 2, 0), 0.2, 1.0, 0.5, 1.0, 1.0)};
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> ang(-1.2, 1.2), ctl(-2.0, 2.0), pos(0.6, 2.4);
  int checked = 0;
  for (const auto& model : all_models()) {
    const bool rests = model->name() == "spherical";  // eq. (6) divides by v: the fixed wings stay above 0
    const int n = model->n_state(), m = model->n_control(), dim = 3 + n + m;
    for (const auto& field : fields) {
      for (double v : {0.0, -0.2, 0.05, 0.3, 2.0}) {
        if (!rests && v <= 0.0) continue;
        ControllerSettings c;
        c.k_u = 3.0;
        c.k_lambda = 1.5;
        c.turn_speed = 0.4;
        VectorXd y(dim);
        y << pos(rng) * 2.0, pos(rng), pos(rng), v, ang(rng), ang(rng), VectorXd::Zero(m);
        for (int i = 0; i < m; ++i) y[3 + n + i] = ctl(rng);
        if (std::hypot(y[0] - 3.0, y[1] - 2.05) < 1.1) y[1] = 0.63;
        const MatrixXd jac = vva_jacobian(*model, *field, c, y);
        for (int j = 0; j < dim; ++j) {
          const double h = 1e-6 * std::max(1.0, std::abs(y[j]));
          VectorXd a = y, b = y;
          a[j] += h;
          b[j] -= h;
          const VectorXd fd = (vva_rate(*model, *field, c, a) - vva_rate(*model, *field, c, b)) / (2 * h);
          EXPECT_LT((fd - jac.col(j)).norm(), 2e-6 * (1.0 + fd.norm()))
              << model->name() << " " << field->kind() << " v " << v << " column " << j;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 300);
}

TEST(Controller, TurnSpeedLeavesTheRestOfPitfall4) {
  // docs/paper.md, pitfall 4: spherical model, v = 0 with the heading across the reference. With eq. (10) as printed
  // the whole right-hand side vanishes there (J_lambda's angle columns are proportional to v): the vehicle
  // never leaves. With turn_speed the heading turns towards the reference at once, and the run arrives.
  const auto sph = make_model("spherical", {});
  AttractorField attractor(Vector3d(2, 2, 2), 1.0, 1.0);
  VectorXd y = VectorXd::Zero(3 + 3 + 6);
  y[4] = M_PI / 2;  // theta: horizontal
  y[5] = M_PI / 2;  // phi: heading +y
  y[0] = 0.0;
  y[1] = 2.0;
  y[2] = 2.0;  // the target is along +x of P: across the heading
  ControllerSettings paper;
  paper.k_u = paper.k_lambda = 1.0;
  EXPECT_LT(vva_rate(*sph, attractor, paper, y).norm(), 1e-15);
  ControllerSettings turning = paper;
  turning.turn_speed = 1.0;
  // With u = 0 (F = 0), Q = K_u B^T lambda_r: lambda_r = (B B^T)^-1 B Q. It asks for no speed yet (the reference is
  // across the heading) and turns phi towards the target (phi decreasing to 0), at K_lambda turn_speed |P_r_dot|.
  const MatrixXd b = sph->actuation_jacobian(y.segment(3, 3), y.segment(6, 6));
  const VectorXd q = attractor_rate(*sph, attractor, turning, y.head(3), y.segment(3, 3), y.segment(6, 6));
  const VectorXd lam_r = (b * b.transpose()).ldlt().solve(b * q);
  EXPECT_NEAR(lam_r[0], 0.0, 1e-12);
  EXPECT_NEAR(lam_r[1], 0.0, 1e-12);
  EXPECT_NEAR(lam_r[2], -1.0, 1e-12);
  EXPECT_LT(attractor_rate(*sph, attractor, paper, y.head(3), y.segment(3, 3), y.segment(6, 6)).norm(), 1e-15);

  SimulationSettings s;
  s.t_end = 60.0;
  s.output_dt = 0.1;
  VectorXd lam(3), u = VectorXd::Zero(6);
  lam << 0.0, M_PI / 2, M_PI / 2;
  const Vector3d p0(0, 0, 0);  // the test_run.py case: from the origin to (2, 2, 2), heading +y
  const auto stalls = simulate(*sph, attractor, {}, p0, lam, u, paper, s);
  const auto arrives = simulate(*sph, attractor, {}, p0, lam, u, turning, s);
  ASSERT_EQ(stalls.end, SimulationEnd::completed) << stalls.message;
  ASSERT_EQ(arrives.end, SimulationEnd::completed) << arrives.message;
  EXPECT_NEAR(stalls.distance.back(), 0.40, 0.03);  // as docs/paper.md, pitfall 4 measured
  EXPECT_LT(arrives.distance.back(), 0.03);         // measured 0.0229 (docs/controller.md)
}

TEST(SampledController, EulerStepHoldAtBoundReleaseAndTheCone) {
  // One command period is u + dt Q (eq. 13 by forward Euler), Q from attractor_rate; a control that crosses its
  // bound is put on it and held while Q pushes outward, released when Q turns inward; a multirotor command outside
  // its tilt cone is scaled onto it (the cone's h = 0), never past it.
  const auto model = make_model("multirotor", {});
  const AttractorField field(Vector3d(5, 0, 1), 1.0, 0.5);
  ControllerSettings c;
  c.k_u = 1.0;
  c.k_lambda = 2.0;
  const VectorXd hover = model->hover_control();
  {
    SampledController s(*model, field, c, hover);
    const Vector3d p(0, 0, 1);
    const VectorXd lam = VectorXd::Zero(3);
    const VectorXd q = attractor_rate(*model, field, c, p, lam, hover);
    const VectorXd u = s.step(0.0, p, lam, 0.01);
    EXPECT_LT((u - (hover + 0.01 * q)).norm(), 1e-14);
  }
  {
    ControllerSettings b = c;
    b.u_min = Eigen::Vector3d(0.2, -1.0, -0.01);
    b.u_max = Eigen::Vector3d(2.0, 1.0, 0.01);  // pitch boxed tight: the field asks for +x, pitch > 0
    SampledController s(*model, field, b, hover);
    VectorXd u;
    for (int k = 0; k < 20; ++k) u = s.step(0.01 * k, Vector3d(0, 0, 1), VectorXd::Zero(3), 0.01);
    EXPECT_EQ(u[2], 0.01);
    EXPECT_EQ(s.held()[2], 1);
    // Past the target the reference points back (-x): Q on pitch turns negative, the hold is released at once and
    // pitch moves down to its lower bound, where it is held in turn.
    u = s.step(1.0, Vector3d(6, 0, 1), Eigen::Vector3d(0.5, 0, 0), 0.01);
    EXPECT_NE(s.held()[2], 1);
    EXPECT_LT(u[2], 0.01);
    for (int k = 0; k < 20; ++k) u = s.step(1.0, Vector3d(6, 0, 1), Eigen::Vector3d(0.5, 0, 0), 0.01);
    EXPECT_EQ(s.held()[2], -1);
    EXPECT_EQ(u[2], -0.01);
    EXPECT_EQ(s.held_inward_seconds(), 0.0);
  }
  {
    ModelParams narrow;
    narrow.scalars["tilt_max"] = 0.05;
    const auto tight = make_model("multirotor", narrow);
    SampledController s(*tight, field, c, hover);
    VectorXd u;
    for (int k = 0; k < 50; ++k) u = s.step(0.01 * k, Vector3d(0, 0, 1), VectorXd::Zero(3), 0.01);
    EXPECT_TRUE(s.cone_held());
    EXPECT_NEAR(std::cos(u[1]) * std::cos(u[2]), std::cos(0.05), 1e-12);
    EXPECT_GE(std::cos(u[1]) * std::cos(u[2]), std::cos(0.05) - 1e-15);
  }
}
