#include "hpfvva/controller.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <chrono>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "hpfvva/sundials.hpp"

namespace hpfvva {
namespace {

struct Rates {
  Vector3d g, pr;
  SmallVector f, lam_r, q;
};

struct RunContext {
  const VehicleModel* model;
  const ReferenceField* field;
  const ShapeList* obstacles;
  const ControllerSettings* c;
  int n, m;
  std::vector<int> bounded;  // indices of bounded controls
  std::vector<int> mode;     // per control: 0 free, +1 held at u_max, -1 held at u_min
  VectorXd noise;
  int n_regular = 0;

  // Eq. (14): u' = K_u J_u^T [K_lambda J_lambda^T (P_r_dot - G) - F]; the actuated control is u + noise.
  Rates rates(const double* y) const {
    Rates r;
    const Eigen::Map<const Vector3d> p(y);
    double ua[16];
    for (int i = 0; i < m; ++i) ua[i] = y[3 + n + i] + noise[i];
    ModelEvaluation e;
    model->evaluate(y + 3, ua, e);
    r.g = e.g;
    r.f = e.f;
    r.pr = field->velocity(p);
    if (c->frozen_local_reference) {
      r.lam_r = c->local_reference;
    } else {
      r.lam_r.noalias() = c->k_lambda * e.jl.transpose() * (r.pr - r.g);  // lambda_r_dot, eq. (10)
    }
    r.q.noalias() = c->k_u * e.ju.transpose() * (r.lam_r - r.f);  // eq. (14)
    return r;
  }

  // The right-hand side of (P, lambda, u), eq. (5) and (14)-(15).
  void rhs(const double* y, double* d) const {
    const Rates r = rates(y);
    for (int k = 0; k < 3; ++k) d[k] = r.g[k];
    for (int k = 0; k < n; ++k) d[3 + k] = r.f[k];
    for (int k = 0; k < m; ++k) d[3 + n + k] = mode[k] != 0 ? 0.0 : r.q[k];  // eq. (15): chi = -Q there
  }

  // Its Jacobian, column-major with leading dimension 3 + n + m. Exact (nested automatic differentiation of
  // G and F) but for the reference field's own derivative dP_r_dot/dP, by central differences of the field.
  // With e = lambda_r_dot - F and d = P_r_dot - G:
  //   d lambda_r_dot = K_lambda [J_lambda^T dP_r_dot + (sum_r d_r G_r'' - J_lambda^T J_lambda) dlambda]
  //   dQ = K_u [(sum_k e_k F_k,u'') d(lambda, u) + J_u^T (d lambda_r_dot - F_lambda dlambda - J_u du)]
  void jacobian(const double* y, double* jac) const {
    const int dim = 3 + n + m;
    auto at = [&](int row, int col) -> double& { return jac[static_cast<std::size_t>(col) * dim + row]; };
    std::fill(jac, jac + static_cast<std::size_t>(dim) * dim, 0.0);
    const Vector3d p(y[0], y[1], y[2]);
    double ua[16];
    for (int i = 0; i < m; ++i) ua[i] = y[3 + n + i] + noise[i];
    ModelEvaluation e;
    model->evaluate(y + 3, ua, e);
    const Vector3d pr = field->velocity(p), dvec = pr - e.g;
    MatrixXd dpr(3, 3);
    for (int k = 0; k < 3; ++k) {
      const double h = 6e-6 * std::max(1.0, std::abs(p[k]));
      Vector3d a = p, b = p;
      a[k] += h;
      b[k] -= h;
      dpr.col(k) = (field->velocity(a) - field->velocity(b)) / (a[k] - b[k]);
    }
    const VectorXd lam_r =
        c->frozen_local_reference ? VectorXd(c->local_reference) : VectorXd(c->k_lambda * e.jl.transpose() * dvec);
    const VectorXd err = lam_r - e.f;
    SecondOrderTerms so;
    model->second_order(y + 3, ua, dvec.data(), err.data(), so);
    for (int r = 0; r < 3; ++r)
      for (int j = 0; j < n; ++j) at(r, 3 + j) = e.jl(r, j);  // dG/dlambda
    for (int r = 0; r < n; ++r) {
      for (int j = 0; j < n; ++j) at(3 + r, 3 + j) = so.f_lambda(r, j);
      for (int j = 0; j < m; ++j) at(3 + r, 3 + n + j) = e.ju(r, j);
    }
    MatrixXd dlr_dp = MatrixXd::Zero(n, 3), dlr_dl = MatrixXd::Zero(n, n);
    if (!c->frozen_local_reference) {
      dlr_dp = c->k_lambda * e.jl.transpose() * dpr;
      dlr_dl = c->k_lambda * (so.h_g - e.jl.transpose() * e.jl);
    }
    const MatrixXd ju = e.ju;
    const MatrixXd dq_dp = c->k_u * ju.transpose() * dlr_dp;
    const MatrixXd dq_dl = c->k_u * (so.h_ul + ju.transpose() * (dlr_dl - so.f_lambda));
    const MatrixXd dq_du = c->k_u * (so.h_uu - ju.transpose() * ju);
    for (int i = 0; i < m; ++i) {
      if (mode[i] != 0) continue;  // held: u_i' = 0
      for (int j = 0; j < 3; ++j) at(3 + n + i, j) = dq_dp(i, j);
      for (int j = 0; j < n; ++j) at(3 + n + i, 3 + j) = dq_dl(i, j);
      for (int j = 0; j < m; ++j) at(3 + n + i, 3 + n + j) = dq_du(i, j);
    }
  }
};

int vva_rhs(double /*t*/, N_Vector yv, N_Vector ydot, void* data) {
  const auto* ctx = static_cast<const RunContext*>(data);
  const double* y = N_VGetArrayPointer(yv);
  double* d = N_VGetArrayPointer(ydot);
  ctx->rhs(y, d);
  for (int k = 0; k < 3 + ctx->n + ctx->m; ++k)
    if (!std::isfinite(d[k])) return 1;  // recoverable: CVODE retries with a smaller step
  return 0;
}

int vva_jacobian(double /*t*/, N_Vector yv, N_Vector /*fy*/, SUNMatrix jac, void* data, N_Vector, N_Vector, N_Vector) {
  const auto* ctx = static_cast<const RunContext*>(data);
  ctx->jacobian(N_VGetArrayPointer(yv), SUNDenseMatrix_Data(jac));
  for (sunindextype k = 0; k < SUNDenseMatrix_LData(jac); ++k)
    if (!std::isfinite(SUNDenseMatrix_Data(jac)[k])) return 1;  // recoverable
  return 0;
}

// Root functions: per bounded control two slots (bounds while free; the outward push while held), then the
// model's regularity conditions, then the clearance to the obstacles.
int vva_roots(double /*t*/, N_Vector yv, double* g, void* data) {
  const auto* ctx = static_cast<const RunContext*>(data);
  const double* y = N_VGetArrayPointer(yv);
  const double* u = y + 3 + ctx->n;
  int k = 0;
  Rates r;
  bool have_rates = false;
  for (int i : ctx->bounded) {
    const double lo = ctx->c->u_min[i], hi = ctx->c->u_max[i];
    if (ctx->mode[i] == 0) {
      g[k++] = std::isfinite(hi) ? hi - u[i] : 1.0;
      g[k++] = std::isfinite(lo) ? u[i] - lo : 1.0;
    } else {
      if (!have_rates) {
        r = ctx->rates(y);
        have_rates = true;
      }
      g[k++] = ctx->mode[i] * r.q[i];  // positive while the attractor pushes outward
      g[k++] = 1.0;
    }
  }
  const Eigen::Map<const VectorXd> lam(y + 3, ctx->n);
  for (double v : ctx->model->regularity(lam)) g[k++] = v;
  if (!ctx->obstacles->empty()) g[k++] = signed_distance(*ctx->obstacles, {y[0], y[1], y[2]});
  return 0;
}

std::string where(double t, const double* y) {
  std::ostringstream s;
  s << "t = " << t << ", P = (" << y[0] << ", " << y[1] << ", " << y[2] << ")";
  return s.str();
}

struct Stats {
  long steps = 0, rhs = 0, jac = 0, jac_rhs = 0, etf = 0, nni = 0;
  void add(void* mem) {
    long v = 0;
    CVodeGetNumSteps(mem, &v);
    steps += v;
    CVodeGetNumRhsEvals(mem, &v);
    rhs += v;
    CVodeGetNumJacEvals(mem, &v);
    jac += v;
    CVodeGetNumLinRhsEvals(mem, &v);
    jac_rhs += v;
    CVodeGetNumErrTestFails(mem, &v);
    etf += v;
    CVodeGetNumNonlinSolvIters(mem, &v);
    nni += v;
  }
};
}  // namespace

namespace {
// A context for evaluating the right-hand side outside a run (no obstacles, no noise).
RunContext probe_context(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                         const std::vector<int>& held) {
  const int n = model.n_state(), m = model.n_control();
  if (!held.empty() && static_cast<int>(held.size()) != m)
    throw std::invalid_argument("probe_context: held has the wrong size");
  return RunContext{&model,           &field, nullptr, &c, n, m, {}, held.empty() ? std::vector<int>(m, 0) : held,
                    VectorXd::Zero(m)};
}
}  // namespace

VectorXd attractor_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                        const Vector3d& p, const VectorXd& lam, const VectorXd& u) {
  VectorXd y(3 + lam.size() + u.size());
  y << p, lam, u;
  return probe_context(model, field, c, {}).rates(y.data()).q;
}

VectorXd vva_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                  const VectorXd& y, const std::vector<int>& held) {
  if (y.size() != 3 + model.n_state() + model.n_control())
    throw std::invalid_argument("vva_rate: y has the wrong size");
  VectorXd d(y.size());
  probe_context(model, field, c, held).rhs(y.data(), d.data());
  return d;
}

MatrixXd vva_jacobian(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                      const VectorXd& y, const std::vector<int>& held) {
  if (y.size() != 3 + model.n_state() + model.n_control())
    throw std::invalid_argument("vva_jacobian: y has the wrong size");
  MatrixXd j(y.size(), y.size());
  probe_context(model, field, c, held).jacobian(y.data(), j.data());
  return j;
}

SimulationResult simulate(const VehicleModel& model, const ReferenceField& field, const ShapeList& obstacles,
                          const Vector3d& position, const VectorXd& local_state, const VectorXd& control,
                          const ControllerSettings& c, const SimulationSettings& s) {
  const int n = model.n_state(), m = model.n_control(), dim = 3 + n + m;
  if (local_state.size() != n) throw std::invalid_argument("simulate: local state has the wrong size");
  if (control.size() != m) throw std::invalid_argument("simulate: control has the wrong size");
  if (!(s.t_end > 0.0) || !(s.output_dt > 0.0) || !(s.rtol > 0.0) || !(s.atol > 0.0))
    throw std::invalid_argument("simulate: t_end, output_dt, rtol and atol must be positive");
  ControllerSettings cs = c;
  if (cs.u_min.size() == 0) cs.u_min = VectorXd::Constant(m, -std::numeric_limits<double>::infinity());
  if (cs.u_max.size() == 0) cs.u_max = VectorXd::Constant(m, std::numeric_limits<double>::infinity());
  if (cs.u_min.size() != m || cs.u_max.size() != m) throw std::invalid_argument("simulate: bounds have the wrong size");
  for (int i = 0; i < m; ++i) {
    if (cs.u_min[i] > cs.u_max[i]) throw std::invalid_argument("simulate: u_min exceeds u_max");
    if (control[i] < cs.u_min[i] || control[i] > cs.u_max[i])
      throw std::invalid_argument("simulate: the initial control " + model.control_names()[i] +
                                  " lies outside its bounds");
  }
  const auto reg0 = model.regularity(local_state);
  for (std::size_t k = 0; k < reg0.size(); ++k)
    if (!(reg0[k] > 0.0))
      throw std::invalid_argument("simulate: the initial local state violates " + model.regularity_names()[k]);

  RunContext ctx{&model, &field, &obstacles, &cs, n, m, {}, std::vector<int>(m, 0), VectorXd::Zero(m)};
  for (int i = 0; i < m; ++i)
    if (std::isfinite(cs.u_min[i]) || std::isfinite(cs.u_max[i])) ctx.bounded.push_back(i);
  ctx.n_regular = static_cast<int>(reg0.size());
  const int nroots = 2 * static_cast<int>(ctx.bounded.size()) + ctx.n_regular + (obstacles.empty() ? 0 : 1);

  std::mt19937_64 rng(s.noise_seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  const bool noisy = s.noise_std.size() == m && s.noise_std.cwiseAbs().maxCoeff() > 0.0;
  auto draw_noise = [&] {
    for (int i = 0; i < m; ++i) ctx.noise[i] = noisy ? s.noise_std[i] * normal(rng) : 0.0;
  };
  draw_noise();

  SimulationResult res;
  res.min_clearance = std::numeric_limits<double>::infinity();
  const auto t_wall = std::chrono::steady_clock::now();
  SunContext sun;
  SerialVector y(dim, sun);
  double* yd = y.data();
  for (int k = 0; k < 3; ++k) yd[k] = position[k];
  for (int k = 0; k < n; ++k) yd[3 + k] = local_state[k];
  for (int k = 0; k < m; ++k) yd[3 + n + k] = control[k];

  const long n_out = static_cast<long>(std::floor(s.t_end / s.output_dt + 1e-9));
  std::vector<double> times;
  for (long k = 0; k <= n_out; ++k) times.push_back(k * s.output_dt);
  if (s.t_end - times.back() > 1e-9 * s.t_end) times.push_back(s.t_end);
  const int width = dim + 3;
  std::vector<double> rows;  // row-major, `width` values a row
  rows.reserve(times.size() * width);
  res.t.reserve(times.size());
  res.e_p.reserve(times.size());
  res.e_lambda.reserve(times.size());
  res.distance.reserve(times.size());
  auto record = [&](double t, const double* state) {
    const Rates r = ctx.rates(state);
    rows.insert(rows.end(), state, state + dim);
    rows.insert(rows.end(), r.pr.data(), r.pr.data() + 3);
    res.t.push_back(t);
    res.e_p.push_back((r.pr - r.g).squaredNorm());          // eq. (27)
    res.e_lambda.push_back((r.lam_r - r.f).squaredNorm());  // eq. (20)
    res.distance.push_back(field.distance(Eigen::Map<const Vector3d>(state)));
    for (int i = 0; i < m; ++i) res.max_abs_q = std::max(res.max_abs_q, std::abs(r.q[i]));
    for (int i : ctx.bounded) res.max_abs_q_bounded = std::max(res.max_abs_q_bounded, std::abs(r.q[i]));
    if (!obstacles.empty())
      res.min_clearance = std::min(res.min_clearance, signed_distance(obstacles, {state[0], state[1], state[2]}));
  };
  // A control that starts on its bound with the attractor pushing outward starts held (a run continued
  // from an earlier one keeps its barrier state this way).
  {
    const Rates r0 = ctx.rates(yd);
    for (int i : ctx.bounded) {
      const double ui = yd[3 + n + i];
      if (ui == cs.u_max[i] && r0.q[i] > 0.0) ctx.mode[i] = +1;
      if (ui == cs.u_min[i] && r0.q[i] < 0.0) ctx.mode[i] = -1;
    }
  }
  record(0.0, yd);

  sundials_check(N_VEnableFusedOps_Serial(y, SUNTRUE), "N_VEnableFusedOps_Serial");
  if (s.compiled_kernels) use_compiled_kernels(y);
  IntegratorMemory<CVodeFree> mem(CVodeCreate(CV_BDF, sun));
  DenseMatrix a(dim, sun, s.compiled_kernels);
  LinearSolver ls(s.compiled_kernels ? dense_lu_solver(sun) : SUNLinSol_Dense(y, a, sun), "SUNLinSol_Dense");
  sundials_check(CVodeInit(mem.get(), vva_rhs, 0.0, y), "CVodeInit");
  sundials_check(CVodeSetUserData(mem.get(), &ctx), "CVodeSetUserData");
  sundials_check(CVodeSStolerances(mem.get(), s.rtol, s.atol), "CVodeSStolerances");
  sundials_check(CVodeSetLinearSolver(mem.get(), ls, a), "CVodeSetLinearSolver");
  if (s.exact_jacobian) sundials_check(CVodeSetJacFn(mem.get(), vva_jacobian), "CVodeSetJacFn");
  sundials_check(CVodeSetMaxNumSteps(mem.get(), s.max_steps), "CVodeSetMaxNumSteps");
  if (nroots > 0) {
    sundials_check(CVodeRootInit(mem.get(), nroots, vva_roots), "CVodeRootInit");
    sundials_check(CVodeSetNoInactiveRootWarn(mem.get()), "CVodeSetNoInactiveRootWarn");
  }
  Stats stats;
  auto reinit = [&](double t) {
    stats.add(mem.get());
    sundials_check(CVodeReInit(mem.get(), t, y), "CVodeReInit");
  };
  const double noise_period = noisy ? 1.0 / s.noise_rate : std::numeric_limits<double>::infinity();
  long segment = 1;
  double t = 0.0;
  std::size_t next = 1;
  SerialVector dense(dim, sun);
  // One step at a time; output rows come from CVODE's interpolant of the step just taken (CVodeGetDky),
  // which avoids stopping the integrator at every output time.
  while (next < times.size()) {
    const double t_noise = segment * noise_period;
    const double tstop = std::min(t_noise, s.t_end);
    sundials_check(CVodeSetStopTime(mem.get(), tstop), "CVodeSetStopTime");
    const int flag = CVode(mem.get(), tstop, y, &t, CV_ONE_STEP);
    if (flag < 0) {
      res.end = "failed";
      res.message = std::string("CVode failed (") + CVodeGetReturnFlagName(flag) + ") at " + where(t, yd);
      break;
    }
    while (next < times.size() && times[next] <= t + 1e-12 * std::max(1.0, t)) {
      sundials_check(CVodeGetDky(mem.get(), std::min(times[next], t), 0, dense), "CVodeGetDky");
      record(times[next], dense.data());
      ++next;
    }
    if (flag == CV_ROOT_RETURN) {
      std::vector<int> info(nroots, 0);
      sundials_check(CVodeGetRootInfo(mem.get(), info.data()), "CVodeGetRootInfo");
      int k = 2 * static_cast<int>(ctx.bounded.size());
      bool stop = false;
      for (int r = 0; r < ctx.n_regular; ++r, ++k)
        if (info[k]) {
          res.end = "failed";
          res.message =
              "the model reached its singular set (" + model.regularity_names()[r] + " violated) at " + where(t, yd);
          stop = true;
        }
      if (!obstacles.empty() && info[k]) {
        res.end = "collided";
        res.message = "entered an obstacle at " + where(t, yd);
        stop = true;
      }
      if (stop) {
        if (res.t.back() < t) record(t, yd);
        break;
      }
      for (std::size_t b = 0; b < ctx.bounded.size(); ++b) {
        const int i = ctx.bounded[b];
        double& ui = yd[3 + n + i];
        if (ctx.mode[i] == 0 && (info[2 * b] || info[2 * b + 1])) {
          const int side = info[2 * b] ? +1 : -1;
          ui = side > 0 ? cs.u_max[i] : cs.u_min[i];
          const Rates r = ctx.rates(yd);
          if (side * r.q[i] > 0.0) ctx.mode[i] = side;  // hold while the attractor pushes outward
        } else if (ctx.mode[i] != 0 && info[2 * b]) {
          ctx.mode[i] = 0;  // the push turned inward: release
        }
      }
      if (++res.barrier_events > s.max_events) {
        res.end = "failed";
        res.message =
            "the barrier switched more than " + std::to_string(s.max_events) + " times (chattering) by " + where(t, yd);
        break;
      }
      reinit(t);
      continue;
    }
    if (flag == CV_TSTOP_RETURN && noisy && t_noise <= s.t_end && std::abs(t - t_noise) <= 1e-12 * std::max(1.0, t)) {
      ++segment;
      draw_noise();
      reinit(t);
    }
  }
  stats.add(mem.get());
  res.t_final = res.t.back();
  res.steps = stats.steps;
  res.rhs_evals = stats.rhs;
  res.jac_evals = stats.jac;
  res.jac_rhs_evals = stats.jac_rhs;
  res.error_test_fails = stats.etf;
  res.nonlinear_iterations = stats.nni;
  res.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_wall).count();
  const auto nrows = static_cast<Eigen::Index>(res.t.size());
  res.rows = Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(rows.data(),
                                                                                                      nrows, width);
  if (!ctx.bounded.empty()) {
    res.barrier_gain = cs.barrier_gain > 0.0 ? cs.barrier_gain : 1.05 * res.max_abs_q_bounded;
    res.barrier_condition_held = res.barrier_gain >= res.max_abs_q_bounded;
  }
  // Never report a state that left its bounds by rounding: clamp held components exactly.
  for (int i : ctx.bounded)
    for (Eigen::Index r = 0; r < res.rows.rows(); ++r)
      res.rows(r, 3 + n + i) = std::clamp(res.rows(r, 3 + n + i), cs.u_min[i], cs.u_max[i]);
  return res;
}

}  // namespace hpfvva
