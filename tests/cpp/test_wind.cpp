// The wind (control/wind.hpp): Dryden gusts against the MIL-F-8785C closed forms, the spatial interpolation,
// and the VVA right-hand side in moving air (P' = G + w) with its Jacobian.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "disk_world.hpp"
#include "hpfvva/control/stepper.hpp"
#include "hpfvva/errors.hpp"
#include "hpfvva/planner/planner.hpp"

using namespace hpfvva;

namespace {
// Sample autocorrelation of one column at lag k (mean removed), over the variance sigma^2.
double autocorrelation(const MatrixXd& s, int col, int lag, double sigma2) {
  const Eigen::VectorXd x = s.col(col).array() - s.col(col).mean();
  const Eigen::Index n = x.size() - lag;
  return x.head(n).dot(x.segment(lag, n)) / static_cast<double>(n) / sigma2;
}

WindField spatial_wind() {
  // wx = 0.2 + 0.05 x - 0.03 y (linear), wy = 0.1 sin(x) cos(y), wz = 0.02 x y on [-1, 7] x [-1, 5], spacing 0.25.
  WindField w(Vector3d(0.05, -0.02, 0.0));
  const double h = 0.25;
  const std::int64_t nx = 33, ny = 25;
  std::vector<double> wx, wy, wz;
  for (std::int64_t i = 0; i < nx; ++i)
    for (std::int64_t j = 0; j < ny; ++j) {
      const double x = -1.0 + h * i, y = -1.0 + h * j;
      wx.push_back(0.2 + 0.05 * x - 0.03 * y);
      wy.push_back(0.1 * std::sin(x) * std::cos(y));
      wz.push_back(0.02 * x * y);
    }
  w.set_spatial(2, Vector3d(-1, -1, 0), Vector3d(h, h, 1), {nx, ny, 1}, wx, wy, wz);
  return w;
}
}  // namespace

TEST(Wind, DrydenSamplesHaveTheMilSpecAutocorrelation) {
  // MIL-F-8785C: R_u(r) = sigma^2 exp(-r / L); R_v(r) = R_w(r) = sigma^2 exp(-r / L) (1 - r / (2 L)), r = V t.
  // The exact sampling gives them at every lag; 400,000 samples over 20,000 correlation times estimate them to
  // about 0.01 (one standard error), checked to 0.05.
  WindField w;
  DrydenSettings s;
  s.intensity = 0.7;
  s.length_scale = 3.0;
  s.airspeed = 3.0;  // tau = L / V = 1 s
  s.period = 0.05;
  s.t_end = 20000.0;
  s.seed = 11;
  w.set_turbulence(s);
  const MatrixXd samples = w.gust_samples();
  ASSERT_GT(samples.rows(), 399000);
  const double sigma2 = s.intensity * s.intensity;
  for (int col = 0; col < 3; ++col) {
    const double var = (samples.col(col).array() - samples.col(col).mean()).square().mean();
    EXPECT_NEAR(var / sigma2, 1.0, 0.05) << "component " << col;
  }
  for (int lag : {5, 10, 20, 40, 60}) {
    const double r = lag * s.period * s.airspeed / s.length_scale;  // r / L
    EXPECT_NEAR(autocorrelation(samples, 0, lag, sigma2), std::exp(-r), 0.05) << "u, lag " << lag;
    for (int col : {1, 2})
      EXPECT_NEAR(autocorrelation(samples, col, lag, sigma2), std::exp(-r) * (1.0 - 0.5 * r), 0.05)
          << "component " << col << ", lag " << lag;
  }
  // At r = 2 L the two forms differ by exp(-2) = 0.135, many standard errors apart.
  EXPECT_GT(autocorrelation(samples, 0, 40, sigma2) - autocorrelation(samples, 1, 40, sigma2), 0.08);
}

TEST(Wind, GustsAreContinuousSmoothAndReproducible) {
  WindField a(Vector3d(0.0, 0.3, 0.0)), b(Vector3d(0.0, 0.3, 0.0)), c(Vector3d(0.0, 0.3, 0.0));
  DrydenSettings s;
  s.intensity = 0.2;
  s.t_end = 20.0;
  s.seed = 5;
  a.set_turbulence(s);
  b.set_turbulence(s);
  s.seed = 6;
  c.set_turbulence(s);
  EXPECT_DOUBLE_EQ(a.sample_period(), 0.05);  // min(0.05, L / (20 V)) with L = 20, V = 1
  // The longitudinal axis is the mean wind's horizontal direction (+y here).
  EXPECT_NEAR((a.gust_axes().col(0) - Vector3d::UnitY()).norm(), 0.0, 1e-15);
  const MatrixXd samples = a.gust_samples();
  for (int k : {0, 7, 100, 399}) {
    const Vector3d g = a.gust(k * a.sample_period());
    EXPECT_NEAR((g - a.gust_axes() * samples.row(k).transpose()).norm(), 0.0, 1e-14) << "sample " << k;
  }
  double diff = 0.0;
  for (double t = 0.0; t < 20.0; t += 0.37) {
    EXPECT_EQ(a.gust(t), b.gust(t));  // the same seed: the same gusts
    diff = std::max(diff, (a.gust(t) - c.gust(t)).norm());
  }
  EXPECT_GT(diff, 0.05);
  // C1 across a sample: one-sided difference quotients agree to O(h).
  const double t0 = 40 * a.sample_period(), h = 1e-6;
  const Vector3d left = (a.gust(t0) - a.gust(t0 - h)) / h, right = (a.gust(t0 + h) - a.gust(t0)) / h;
  EXPECT_LT((left - right).norm(), 1e-3 * (1.0 + left.norm()));
}

TEST(Wind, SpatialFieldReproducesLinearWindAndItsGradient) {
  const WindField w = spatial_wind();
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> ux(-1.0, 7.0), uy(-1.0, 5.0);
  for (int k = 0; k < 200; ++k) {
    const Vector3d p(ux(rng), uy(rng), 3.0);
    EXPECT_NEAR(w.known(p)[0], 0.05 + 0.2 + 0.05 * p[0] - 0.03 * p[1], 1e-13);  // Catmull-Rom is exact on lines
    EXPECT_NEAR(w.known(p)[1], -0.02 + 0.1 * std::sin(p[0]) * std::cos(p[1]), 1e-3);
    const Eigen::Matrix3d g = w.known_gradient(p);
    EXPECT_NEAR(g(0, 0), 0.05, 1e-12);
    EXPECT_NEAR(g(0, 1), -0.03, 1e-12);
    EXPECT_EQ(g(0, 2), 0.0);
    for (int j = 0; j < 2; ++j) {  // the gradient is the interpolant's own derivative
      Vector3d a = p, b = p;
      a[j] += 1e-6;
      b[j] -= 1e-6;
      EXPECT_NEAR(g(1, j), (w.known(a)[1] - w.known(b)[1]) / 2e-6, 1e-7);
    }
  }
  EXPECT_THROW(WindField(Vector3d(NAN, 0, 0)), SettingError);
  WindField bad;
  EXPECT_THROW(
      bad.set_spatial(2, Vector3d::Zero(), Vector3d::Ones(), {2, 2, 1}, {0, 0, 0, NAN}, {0, 0, 0, 0}, {0, 0, 0, 0}),
      SettingError);
  DrydenSettings s;
  s.intensity = -0.1;
  EXPECT_THROW(bad.set_turbulence(s), SettingError);
}

TEST(Wind, SpatialInterpolationConvergesAtThirdOrder) {
  // Catmull-Rom interpolation of a smooth wind: halving the spacing divides the interior error by about 8.
  auto max_error = [](double h) {
    const std::int64_t n = static_cast<std::int64_t>(std::llround(4.0 / h)) + 1;
    std::vector<double> wx, zero;
    for (std::int64_t i = 0; i < n; ++i)
      for (std::int64_t j = 0; j < n; ++j) {
        wx.push_back(std::sin(1.3 * h * i) * std::cos(0.7 * h * j));
        zero.push_back(0.0);
      }
    WindField w;
    w.set_spatial(2, Vector3d::Zero(), Vector3d(h, h, 1), {n, n, 1}, wx, zero, zero);
    double err = 0.0;
    for (double x = 1.0; x <= 3.0; x += 0.0371)
      for (double y = 1.0; y <= 3.0; y += 0.0413)
        err = std::max(err, std::abs(w.known(Vector3d(x, y, 0))[0] - std::sin(1.3 * x) * std::cos(0.7 * y)));
    return err;
  };
  const double e1 = max_error(0.2), e2 = max_error(0.1), e3 = max_error(0.05);
  EXPECT_GT(e1 / e2, 6.0);
  EXPECT_GT(e2 / e3, 6.0);
  EXPECT_LT(e1 / e2, 10.0);
}

TEST(Wind, RightHandSideInWindAndItsJacobian) {
  // P' = G + w(P, t); with compensation the controller is asked for P_r_dot - w_known; the Jacobian (dw/dP in
  // the P block, the known wind inside the reference's own differences) against central differences.
  const PlanResult planned = plan_disk_world();
  ASSERT_EQ(planned.status, PlanStatus::reached);
  auto wind = std::make_shared<WindField>(spatial_wind());
  DrydenSettings gusts;
  gusts.intensity = 0.1;
  wind->set_turbulence(gusts);
  auto drift = std::make_shared<HarmonicReference>(planned.field, Vector3d(5.5, 2, 0), 0.2, 1.0, 0.5, 1.0, 1.0);
  drift->fly_airspeed(wind);
  std::vector<std::shared_ptr<ReferenceField>> fields = {
      std::make_shared<LineField>(Vector3d(0, 2, 2), Vector3d(1, 0, 0), 1.0, M_PI / 3, 1.0),
      std::make_shared<HarmonicReference>(planned.field, Vector3d(5.5, 2, 0), 0.2, 1.0, 0.5, 1.0, 1.0), drift};
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ang(-1.2, 1.2), spd(0.5, 2.0), ctl(-2.0, 2.0), pos(0.6, 2.4);
  int checked = 0;
  for (const auto& model : {make_model("fixed_wing", {}), make_model("spherical", {})}) {
    const int n = model->n_state(), m = model->n_control(), dim = 3 + n + m;
    for (const auto& field : fields)
      for (bool compensate : {true, false}) {
        ControllerSettings c;
        c.k_u = 3.0;
        c.k_lambda = 1.5;
        c.wind_compensation = compensate;
        VectorXd y(dim);
        y << pos(rng) * 2.0, 0.63, pos(rng), spd(rng), ang(rng), ang(rng), VectorXd::Zero(m);
        for (int i = 0; i < m; ++i) y[3 + n + i] = ctl(rng);
        const double t = 1.234;
        const VectorXd still = vva_rate(*model, *field, c, y);
        const VectorXd moving = vva_rate(*model, *field, c, y, {}, wind.get(), t);
        const Vector3d w = wind->at(y.head<3>(), t);
        EXPECT_NEAR((moving.head<3>() - still.head<3>() - w).norm(), 0.0, 1e-14);  // P' = G + w
        if (!compensate) EXPECT_EQ(moving.tail(n + m), still.tail(n + m));         // the paper's eq. (14): blind to w
        const MatrixXd jac = vva_jacobian(*model, *field, c, y, {}, wind.get(), t);
        for (int j = 0; j < dim; ++j) {
          const double h = 1e-6 * std::max(1.0, std::abs(y[j]));
          VectorXd a = y, b = y;
          a[j] += h;
          b[j] -= h;
          const VectorXd fd =
              (vva_rate(*model, *field, c, a, {}, wind.get(), t) - vva_rate(*model, *field, c, b, {}, wind.get(), t)) /
              (2 * h);
          EXPECT_LT((fd - jac.col(j)).norm(), 2e-6 * (1.0 + fd.norm()))
              << model->name() << " " << field->kind() << " compensate " << compensate << " column " << j;
          ++checked;
        }
      }
  }
  EXPECT_GT(checked, 100);
}

TEST(Wind, MultirotorFeelsTheWindAsAirspeedDrag) {
  // Contract v3, "Multirotor": P' = v, v' = F - D (v - w) (the plant in the true wind, gusts included); eq. (14)
  // compares lambda_r_dot with F + D w_c, w_c the true wind (lambda_rate measured), the known one (compensating) or
  // none; the reference is not lessened. The Jacobian (D dw/dP in the v block, the controller's wind in Q's)
  // against central differences of the right-hand side.
  const PlanResult planned = plan_disk_world();
  ASSERT_EQ(planned.status, PlanStatus::reached);
  auto wind = std::make_shared<WindField>(spatial_wind());
  DrydenSettings gusts;
  gusts.intensity = 0.1;
  wind->set_turbulence(gusts);
  const auto field = std::make_shared<HarmonicReference>(planned.field, Vector3d(5.5, 2, 0), 0.2, 1.0, 0.5, 1.0, 1.0);
  const auto model = make_model("multirotor", {});
  const Vector3d d = model->drag();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> vel(-0.8, 0.8), tilt(-0.3, 0.3), thrust(0.6, 1.4), pos(0.6, 2.4);
  const int n = 3, m = 3, dim = 9;
  int checked = 0;
  for (int mode = 0; mode < 3; ++mode) {  // blind, compensating, measured
    ControllerSettings c;
    c.k_u = 1.0;
    c.k_lambda = 2.0;
    c.wind_compensation = mode == 1;
    c.measured_lambda_rate = mode == 2;
    for (int trial = 0; trial < 4; ++trial) {
      VectorXd y(dim);
      y << pos(rng) * 2.0, pos(rng), 0.63, vel(rng), vel(rng), vel(rng), thrust(rng), tilt(rng), tilt(rng);
      const double t = 1.234 + trial;
      const VectorXd still = vva_rate(*model, *field, c, y);
      const VectorXd moving = vva_rate(*model, *field, c, y, {}, wind.get(), t);
      const Vector3d w = wind->at(y.head<3>(), t);
      EXPECT_NEAR((moving.head<3>() - still.head<3>()).norm(), 0.0, 1e-15);  // P' = v: no drift
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(moving[3 + k] - still[3 + k], d[k] * w[k], 1e-14);
      // The controller's u' differs from the still air's by K_u J_u^T (-D w_c).
      const Vector3d wc = mode == 2 ? w : mode == 1 ? wind->known(y.head<3>()) : Vector3d::Zero();
      const MatrixXd ju = model->actuation_jacobian(y.segment(3, n), y.tail(m));
      const VectorXd expect = -c.k_u * ju.transpose() * (d.cwiseProduct(wc));
      EXPECT_LT((moving.tail(m) - still.tail(m) - expect).norm(), 1e-12) << "mode " << mode;
      const MatrixXd jac = vva_jacobian(*model, *field, c, y, {}, wind.get(), t);
      for (int j = 0; j < dim; ++j) {
        const double h = 1e-6 * std::max(1.0, std::abs(y[j]));
        VectorXd a = y, b = y;
        a[j] += h;
        b[j] -= h;
        const VectorXd fd =
            (vva_rate(*model, *field, c, a, {}, wind.get(), t) - vva_rate(*model, *field, c, b, {}, wind.get(), t)) /
            (2 * h);
        EXPECT_LT((fd - jac.col(j)).norm(), 2e-6 * (1.0 + fd.norm())) << "mode " << mode << " column " << j;
        ++checked;
      }
    }
  }
  EXPECT_EQ(checked, 3 * 4 * 9);
}

TEST(Wind, DriftReferenceFliesTheAirspeedThroughTheWindTriangle) {
  // The drift field's reference: along the field's direction d, the ground speed g with |g d - w| = speed.
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {6, 4, 0}, 0.1);
  st.start = {0.5, 2.0, 0};
  st.goal = {5.5, 2.0, 0};
  const PlanResult planned = plan(st);
  auto wind = std::make_shared<WindField>(Vector3d(0.3, 0.4, 0.0));
  HarmonicReference ref(planned.field, Vector3d(5.5, 2, 0), 0.2, 1.0, 0.0, 1.0, 0.0);
  ref.fly_airspeed(wind);
  for (const Vector3d p : {Vector3d(1.0, 1.0, 1.0), Vector3d(3.0, 3.5, 1.0), Vector3d(4.0, 0.5, 1.0)}) {
    const Vector3d v = ref.velocity(p);
    EXPECT_NEAR((v - wind->known(p)).norm(), 1.0, 1e-12);  // the airspeed asked for is `speed`
    Vec3 d;
    ASSERT_TRUE(planned.field->direction({p[0], p[1], 0.0}, d));
    EXPECT_NEAR(v.normalized().dot(Vector3d(d[0], d[1], 0.0)), 1.0, 1e-12);  // along the field's direction
  }
}

namespace {
// The two-route world of scenarios/wind: a block between start and goal, a tailwind band (+x) north of it and a
// headwind band (-x) south of it, at h = 0.2.
PlannerSettings two_routes(double gain, SolverMethod method) {
  PlannerSettings st;
  st.grid = Grid::from_box(2, {0, 0, 0}, {20, 12, 0}, 0.2);
  st.obstacles = {std::make_shared<BoxShape>(2, Vec3{6.0, 4.5, 0}, Vec3{14.0, 9.0, 0})};
  st.start = {2.0, 6.5, 0};
  st.goal = {18.0, 6.5, 0};
  st.goal_radius = 0.3;
  st.method = method;
  st.drift = true;
  st.drift_gain = gain;
  st.drift_speed = 1.0;
  const Grid& g = st.grid;
  st.drift_wind.assign(3 * g.size(), 0.0);
  for (std::int64_t i = 0; i < g.size(); ++i) {
    const Vec3 p = g.node(i);
    auto smooth = [](double a, double lo, double hi) {
      const double s = std::clamp((a - lo) / (hi - lo), 0.0, 1.0);
      return s * s * (3.0 - 2.0 * s);
    };
    const double band = smooth(p[0], 3.5, 6.0) * (1.0 - smooth(p[0], 14.0, 16.5));
    st.drift_wind[3 * i] = 0.5 * band * std::tanh((p[1] - 6.75) / 0.75);
  }
  return st;
}
}  // namespace

TEST(DriftPlanner, ZeroGainIsEquationOneExactly) {
  PlannerSettings drift = two_routes(0.0, SolverMethod::direct), plain = drift;
  plain.drift = false;
  const PlanResult a = plan(drift), b = plan(plain);
  EXPECT_EQ(a.problem, ProblemType::drift);
  EXPECT_EQ(b.problem, ProblemType::harmonic);
  ASSERT_EQ(a.field->attraction().size(), b.field->attraction().size());
  for (std::size_t i = 0; i < a.field->attraction().size(); ++i) {
    ASSERT_EQ(a.field->attraction()[i].m, b.field->attraction()[i].m) << "node " << i;
    ASSERT_EQ(a.field->attraction()[i].e, b.field->attraction()[i].e) << "node " << i;
  }
  ASSERT_EQ(a.path.points.size(), b.path.points.size());
  for (std::size_t k = 0; k < a.path.points.size(); ++k) EXPECT_EQ(a.path.points[k], b.path.points[k]);
}

TEST(DriftPlanner, TakesTheTailwindRouteAndKeepsTheMaximumPrinciple) {
  const PlanResult plain = plan(two_routes(0.0, SolverMethod::direct));
  const PlanResult drift = plan(two_routes(2.0, SolverMethod::direct));
  ASSERT_EQ(plain.status, PlanStatus::reached);
  ASSERT_EQ(drift.status, PlanStatus::reached);
  EXPECT_EQ(drift.drift.status, DirectionalStatus::settled);
  auto north = [](const PlanResult& r) {
    double y = 0.0;
    for (const auto& p : r.path.points) y = std::max(y, p[1]);
    return y > 9.0;
  };
  EXPECT_FALSE(north(plain));  // eq. (1) takes the wider south corridor, into the headwind
  EXPECT_TRUE(north(drift));   // the drift field takes the tailwind
  // Maximum principle: every free node has a neighbour of strictly larger W (no local minimum of V), for the
  // conductivities the iteration stopped at.
  EXPECT_EQ(drift.field->count_flat(0.0, true), 0);
  EXPECT_GT(drift.drift.sigma_max, 2.0);
  EXPECT_LT(drift.drift.sigma_min, 0.5);
  // Every free start connected to the goal reaches it.
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ux(0.3, 19.7), uy(0.3, 11.7);
  PlannerSettings st = two_routes(2.0, SolverMethod::direct);
  int starts = 0;
  while (starts < 25) {
    const Vec3 s{ux(rng), uy(rng), 0.0};
    if (st.obstacles[0]->signed_distance(s) < 0.3) continue;
    const KinematicPath path = path_from(st, drift, s);
    EXPECT_EQ(path.status, PathStatus::reached) << "from (" << s[0] << ", " << s[1] << ")";
    ++starts;
  }
}

TEST(MultigridDrift, AgreesWithTheDirectSolve) {
  const PlanResult d = plan(two_routes(2.0, SolverMethod::direct));
  const PlanResult m = plan(two_routes(2.0, SolverMethod::multigrid));
  ASSERT_EQ(m.solver.method, SolverMethod::multigrid);
  const auto ld = d.field->log_attraction(), lm = m.field->log_attraction();
  double worst = 0.0;
  for (std::size_t i = 0; i < ld.size(); ++i)
    if (std::isfinite(ld[i])) worst = std::max(worst, std::abs(ld[i] - lm[i]) / std::max(1.0, std::abs(ld[i])));
  EXPECT_LT(worst, 1e-4);
  EXPECT_EQ(m.status, PlanStatus::reached);
}
