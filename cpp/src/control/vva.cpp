#include "hpfvva/control/vva.hpp"

#include <algorithm>
#include <cmath>

#include "hpfvva/errors.hpp"

namespace hpfvva {

VvaSystem::VvaSystem(const VehicleModel& model, const ReferenceField& field, const ShapeList* obstacles,
                     const ControllerSettings& controller)
    : model_(&model),
      field_(&field),
      obstacles_(obstacles),
      c_(controller),
      barrier_(
          controller.u_min.size() ? controller.u_min
                                  : VectorXd::Constant(model.n_control(), -std::numeric_limits<double>::infinity()),
          controller.u_max.size() ? controller.u_max
                                  : VectorXd::Constant(model.n_control(), std::numeric_limits<double>::infinity())),
      n_(model.n_state()),
      m_(model.n_control()),
      n_regular_(static_cast<int>(model.regularity_names().size())),
      noise_(VectorXd::Zero(model.n_control())) {
  if (barrier_.modes().size() != static_cast<std::size_t>(m_))
    throw SettingError("u_min", "the bounds must have one entry per control");
  int roll = -1, pitch = -1;
  double tilt_max = 0.0;
  if (model.tilt_cone(roll, pitch, tilt_max)) barrier_.set_cone(roll, pitch, tilt_max);
  gain_u_ = VectorXd::Constant(m_, controller.k_u);
  weight_l_ = VectorXd::Ones(n_);
  if (controller.lambda_scale.size()) {
    if (controller.lambda_scale.size() != n_) throw SettingError("lambda_scale", "must have one entry per state");
    for (int i = 0; i < n_; ++i) {
      const double s = controller.lambda_scale[i];
      if (!(s > 0.0) || !std::isfinite(s)) throw SettingError("lambda_scale", "every entry must be a positive number");
      weight_l_[i] = s * s;
    }
  }
  if (controller.u_scale.size()) {
    if (controller.u_scale.size() != m_) throw SettingError("u_scale", "must have one entry per control");
    for (int i = 0; i < m_; ++i) {
      const double s = controller.u_scale[i];
      if (!(s > 0.0) || !std::isfinite(s)) throw SettingError("u_scale", "every entry must be a positive number");
      gain_u_[i] *= s * s;
    }
  }
}

// Eq. (14): u' = K_u J_u^T [K_lambda J_lambda^T (P_r_dot - G) - F]; the actuated control is u + noise.
Vector3d VvaSystem::compensated(const Vector3d& p) const {
  // A model with airspeed drag flies its ground velocity: the reference is not lessened; the known wind enters
  // the controller's F instead (rates()).
  return wind_ != nullptr && c_.wind_compensation && !model_->airspeed_drag() ? wind_->known(p) : Vector3d::Zero();
}

AttractorRates VvaSystem::rates(double t, const double* y) const {
  AttractorRates r;
  const Eigen::Map<const Vector3d> p(y);
  double ua[16];
  for (int i = 0; i < m_; ++i) ua[i] = y[3 + n_ + i] + noise_[i];
  ModelEvaluation e;
  model_->evaluate(y + 3, ua, e);
  r.g = e.g;
  r.f = e.f;
  r.pr = reference(p, r.g);
  SmallVector f_ctrl = r.f;  // the lambda' eq. (14) compares with lambda_r_dot
  if (wind_ != nullptr) {
    r.wind = wind_->at(p, t);
    r.ground = r.pr + compensated(p);
    if (model_->airspeed_drag()) {
      // v' = ... - D (v - w): the plant's F in the true wind; the controller's with the known wind when
      // compensating, the true one when lambda' is measured, none for eq. (14) blind to the wind.
      const Vector3d d = model_->drag(), known = controller_wind(p, t);
      for (int k = 0; k < 3; ++k) {
        r.f[k] += d[k] * r.wind[k];
        f_ctrl[k] += d[k] * known[k];
      }
    } else {
      r.drift = r.wind;
    }
  } else {
    r.ground = r.pr;
  }
  if (c_.frozen_local_reference) {
    r.lam_r = c_.local_reference;
  } else {
    // lambda_r_dot = K_lambda J_lambda^T P_e (10)
    const double lv = turns_from_rest() ? lifted_speed(y[3 + model_->speed_index()], p) : 0.0;
    r.lam_r.noalias() = c_.k_lambda * (weight_l_.asDiagonal() * (force_jacobian(y + 3, ua, e, lv).transpose() * (r.pr - r.g)));
    if (uses_feed_forward()) r.lam_r += flown_feed_forward(p, y + 3, e);
  }
  r.q.noalias() = gain_u_.asDiagonal() * (e.ju.transpose() * (r.lam_r - f_ctrl));  // eq. (14)
  return r;
}

Vector3d VvaSystem::controller_wind(const Vector3d& p, double t) const {
  if (wind_ == nullptr || !model_->airspeed_drag()) return Vector3d::Zero();
  if (c_.measured_lambda_rate) return wind_->at(p, t);
  return c_.wind_compensation ? wind_->known(p) : Vector3d::Zero();
}

Vector3d VvaSystem::reference(const Vector3d& p, const Vector3d& g) const {
  Vector3d pr = field_->velocity(p) - compensated(p);  // G + w = P_r_dot: the airspeed asked for
  const double v_min = model_->stall_speed(), speed = g.norm();
  if (v_min > 0.0 && speed > 0.0) {
    const Vector3d heading = g / speed;
    const double along = heading.dot(pr);
    if (along < v_min) {
      // Never ask for less than the stall speed. A reference behind the vehicle (along < 0) becomes a full
      // turn towards it, the perpendicular part at the reference's whole magnitude: a vehicle that cannot stop
      // turns back (straight behind: to the right, which the rules of the air prescribe).
      // The turn is horizontal (a bank), the reference's own vertical part kept: a turn scaled up in the
      // vertical plane would pitch the vehicle up and trade its speed for height.
      Vector3d perp = pr - along * heading;
      const double level = std::hypot(pr[0], pr[1]);
      if (along < 0.0 && level > 0.0) {
        Vector3d side(perp[0], perp[1], 0.0);
        if (side.norm() > 1e-9 * level) {
          side *= level / side.norm();
        } else {
          const Vector3d right = heading.cross(Vector3d::UnitZ());
          side = right.norm() > 1e-9 ? Vector3d(level * right.normalized()) : Vector3d::Zero();
        }
        perp = side + Vector3d(0.0, 0.0, pr[2]);
      }
      pr = v_min * heading + perp;
    }
  }
  return pr;
}

double VvaSystem::lifted_speed(double v, const Vector3d& p) const {
  const double pr = (field_->velocity(p) - compensated(p)).norm();
  const double rho = field_->speed > 0.0 ? std::clamp(pr / field_->speed, kMinRamp, 1.0) : 1.0;
  double f = 0.0;
  if (pr > 0.0) {
    const double x = v / pr;
    f = std::abs(x) < 1.0 ? (1.0 - x * x) * (1.0 - x * x) : 0.0;
  } else {
    f = v == 0.0 ? 1.0 : 0.0;
  }
  const double lift = c_.turn_speed / rho;
  return std::sqrt(v * v + lift * lift * f);
}

VvaSystem::ForceJacobian VvaSystem::force_jacobian(const double* lam, const double* u, const ModelEvaluation& e,
                                                   double lifted_v, double* lifted) const {
  if (!turns_from_rest()) return e.jl;
  const int s = model_->speed_index();
  double lt[16];
  std::copy(lam, lam + n_, lt);
  lt[s] = lifted_v;
  ModelEvaluation at;
  model_->evaluate(lt, u, at);
  ForceJacobian j = at.jl;
  j.col(s) = e.jl.col(s);  // the speed's own column is the model's
  if (lifted != nullptr) std::copy(lt, lt + n_, lifted);
  return j;
}

// J_lambda^+ (dP_r_dot/dt along G): the rate of lambda that keeps G turning with the reference along the motion.
// The pseudo-inverse is damped, J^T (J J^T + mu I)^-1 with mu = 1e-9 |J|^2, so that it stays continuous where
// J_lambda loses rank (v -> 0).
SmallVector VvaSystem::feed_forward(const Vector3d& p, const double* lam, const ModelEvaluation& e) const {
  (void)lam;
  // d/dt of the reference along the motion: a central difference along G over the distance flown in
  // feed_forward_window seconds (a jump of the reference, as at a goal region's edge, becomes a turn spread over
  // that window, not a spike). The floored reference's, so that at the stall floor nothing asks to fly slower.
  const double tau = c_.feed_forward_window;
  const Vector3d along = (reference(p + 0.5 * tau * e.g, e.g) - reference(p - 0.5 * tau * e.g, e.g)) / tau;
  const Eigen::Matrix3d jjt = e.jl * e.jl.transpose();
  const double mu = 1e-9 * std::max(jjt.trace(), 1e-300);
  const auto solver = (jjt + mu * Eigen::Matrix3d::Identity()).ldlt();
  SmallVector ff = e.jl.transpose() * solver.solve(along);
  const double v_min = model_->stall_speed(), speed = e.g.norm();
  if (v_min > 0.0 && speed > 0.0) {
    // The stall floor holds for the whole local reference: the feedback part asks for the speed change
    // K_lambda (heading . P_r_dot - |G|) >= K_lambda (v_min - |G|); the feed-forward may use only the slack.
    const Vector3d heading = e.g / speed;
    const double slack =
        c_.k_lambda * (model_->speed_index() >= 0 ? weight_l_[model_->speed_index()] : 1.0) *
        (heading.dot(reference(p, e.g)) - v_min);
    const double asked = heading.dot(e.jl * ff);  // the rate of |G| the feed-forward asks for
    if (asked < -slack) ff += e.jl.transpose() * solver.solve(Vector3d((-slack - asked) * heading));
  }
  return ff;
}

SmallVector VvaSystem::flown_feed_forward(const Vector3d& p, const double* lam, const ModelEvaluation& e) const {
  const double w = c_.feed_forward ? 1.0 : field_->feed_forward_weight(p);
  if (!(w > 0.0)) return SmallVector::Zero(n_);
  return w * feed_forward(p, lam, e);
}

// (P, lambda, u)' = (G, F, Q + chi): eq. (5), (14) and (15).
void VvaSystem::rhs(double t, const double* y, double* d) const {
  const AttractorRates r = rates(t, y);
  for (int k = 0; k < 3; ++k) d[k] = r.g[k] + r.drift[k];
  for (int k = 0; k < n_; ++k) d[3 + k] = r.f[k];
  barrier_.rates(y + 3 + n_, r.q.data(), d + 3 + n_);
}

// Exact (nested automatic differentiation of G and F) but for the reference's own derivatives (dP_r_dot/dP;
// the stall floor's d/dlambda; the feed-forward term), by central differences. With e = lambda_r_dot - F and d =
// P_r_dot - G:
//   d lambda_r_dot = K_lambda [J_lambda^T dP_r_dot + (sum_r d_r G_r'' - J_lambda^T J_lambda) dlambda]
//   dQ = K_u [(sum_k e_k F_k,u'') d(lambda, u) + J_u^T (d lambda_r_dot - F_lambda dlambda - J_u du)]
void VvaSystem::jacobian(double t, const double* y, double* jac) const {
  const int n = n_, m = m_, dim = this->dim();
  auto at = [&](int row, int col) -> double& { return jac[static_cast<std::size_t>(col) * dim + row]; };
  std::fill(jac, jac + static_cast<std::size_t>(dim) * dim, 0.0);
  const Vector3d p(y[0], y[1], y[2]);
  double ua[16];
  for (int i = 0; i < m; ++i) ua[i] = y[3 + n + i] + noise_[i];
  ModelEvaluation e;
  model_->evaluate(y + 3, ua, e);
  const Vector3d pr = reference(p, e.g), dvec = pr - e.g;
  // d(reference)/dP and, where the stall floor is active, d(reference)/dlambda (central differences).
  Eigen::Matrix3d dpr;
  for (int k = 0; k < 3; ++k) {
    const double h = 6e-6 * std::max(1.0, std::abs(p[k]));
    Vector3d a = p, b = p;
    a[k] += h;
    b[k] -= h;
    dpr.col(k) = (reference(a, e.g) - reference(b, e.g)) / (a[k] - b[k]);
  }
  MatrixXd dpr_dl = MatrixXd::Zero(3, n);
  const bool floored = model_->stall_speed() > 0.0 && (pr - (field_->velocity(p) - compensated(p))).squaredNorm() > 0.0;
  // The feed-forward term's derivatives (central differences of the whole term).
  MatrixXd dff_dp = MatrixXd::Zero(n, 3), dff_dl = MatrixXd::Zero(n, n);
  if (floored || uses_feed_forward()) {
    double lam[16];
    std::copy(y + 3, y + 3 + n, lam);
    auto eval_at = [&](const double* l) {
      ModelEvaluation ek;
      model_->evaluate(l, ua, ek);
      return ek;
    };
    for (int j = 0; j < n; ++j) {
      const double h = 6e-6 * std::max(1.0, std::abs(lam[j]));
      double la[16], lb[16];
      std::copy(lam, lam + n, la);
      std::copy(lam, lam + n, lb);
      la[j] += h;
      lb[j] -= h;
      const ModelEvaluation ea = eval_at(la), eb = eval_at(lb);
      if (floored) dpr_dl.col(j) = (reference(p, ea.g) - reference(p, eb.g)) / (la[j] - lb[j]);
      if (uses_feed_forward())
        dff_dl.col(j) = (flown_feed_forward(p, la, ea) - flown_feed_forward(p, lb, eb)) / (la[j] - lb[j]);
    }
    if (uses_feed_forward()) {
      for (int k = 0; k < 3; ++k) {
        const double h = 6e-6 * std::max(1.0, std::abs(p[k]));
        Vector3d a = p, b = p;
        a[k] += h;
        b[k] -= h;
        dff_dp.col(k) = (flown_feed_forward(a, lam, e) - flown_feed_forward(b, lam, e)) / (a[k] - b[k]);
      }
    }
  }
  double lifted[16];
  const int si = model_->speed_index();
  const double lv = turns_from_rest() ? lifted_speed(y[3 + si], p) : 0.0;
  const ForceJacobian jf = force_jacobian(y + 3, ua, e, lv, lifted);  // e.jl unless turning from rest
  VectorXd lam_r =
      c_.frozen_local_reference ? VectorXd(c_.local_reference)
                                : VectorXd(c_.k_lambda * (weight_l_.asDiagonal() * (jf.transpose() * dvec)));
  if (uses_feed_forward()) lam_r += flown_feed_forward(p, y + 3, e);
  VectorXd err = lam_r - e.f;  // lambda_r_dot less the controller's F (with the wind its drag model is given)
  if (model_->airspeed_drag()) {
    const Vector3d d = model_->drag(), cw = controller_wind(p, t);
    for (int k = 0; k < 3; ++k) err[k] -= d[k] * cw[k];
  }
  SecondOrderTerms so;
  model_->second_order(y + 3, ua, dvec.data(), err.data(), so);
  // The lifted speed's dependence on v and on P (through rho and |P_r_dot|), by central differences.
  MatrixXd dlift_dp = MatrixXd::Zero(n, 3);
  if (turns_from_rest() && !c_.frozen_local_reference) {
    // d/dlambda_k (d . dG/dlambda_j at the lifted state): the Hessian there, its speed column times
    // d(lifted speed)/dv; the speed's own row (dG/dv at lambda) is the model's.
    const int s = model_->speed_index();
    SecondOrderTerms at;
    model_->second_order(lifted, ua, dvec.data(), err.data(), at);
    MatrixXd hg = at.h_g;
    const double v = y[3 + s];
    Eigen::RowVector3d dlift = Eigen::RowVector3d::Zero();
    for (int k = 0; k < 3; ++k) {
      const double h = 6e-6 * std::max(1.0, std::abs(p[k]));
      Vector3d a = p, b = p;
      a[k] += h;
      b[k] -= h;
      dlift[k] = (lifted_speed(v, a) - lifted_speed(v, b)) / (a[k] - b[k]);
    }
    const double hv = 6e-6 * std::max(1.0, std::abs(v));
    const double dlift_dv = (lifted_speed(v + hv, p) - lifted_speed(v - hv, p)) / (2.0 * hv);
    dlift_dp = hg.col(s) * dlift;  // rows j: d/d(lifted) of (d . dG/dlambda_j) at the lifted state
    dlift_dp.row(s).setZero();     // the speed's own row is the model's, not lifted
    hg.col(s) *= dlift_dv;
    hg.row(s) = so.h_g.row(s);
    so.h_g = hg;
  }
  for (int r = 0; r < 3; ++r)
    for (int j = 0; j < n; ++j) at(r, 3 + j) = e.jl(r, j);  // dG/dlambda
  MatrixXd dfc_dp = MatrixXd::Zero(n, 3);                   // d(the controller's F)/dP: the known wind's drag
  if (wind_ != nullptr && wind_->has_spatial()) {           // dw/dP (the gusts do not depend on P)
    const Eigen::Matrix3d dw = wind_->known_gradient(p);
    if (model_->airspeed_drag()) {
      const Vector3d dr = model_->drag();
      for (int r = 0; r < 3; ++r)
        for (int j = 0; j < 3; ++j) at(3 + r, j) = dr[r] * dw(r, j);
      if (c_.measured_lambda_rate || c_.wind_compensation)
        for (int r = 0; r < 3; ++r)
          for (int j = 0; j < 3; ++j) dfc_dp(r, j) = dr[r] * dw(r, j);
    } else {
      for (int r = 0; r < 3; ++r)
        for (int j = 0; j < 3; ++j) at(r, j) = dw(r, j);
    }
  }
  for (int r = 0; r < n; ++r) {
    for (int j = 0; j < n; ++j) at(3 + r, 3 + j) = so.f_lambda(r, j);
    for (int j = 0; j < m; ++j) at(3 + r, 3 + n + j) = e.ju(r, j);
  }
  // (the lambda rows' wind terms were set above, before these: keep them)

  MatrixXd dlr_dp = MatrixXd::Zero(n, 3), dlr_dl = MatrixXd::Zero(n, n);
  if (!c_.frozen_local_reference) {
    dlr_dp = c_.k_lambda * (weight_l_.asDiagonal() * (jf.transpose() * dpr + dlift_dp)) + dff_dp;
    dlr_dl = c_.k_lambda * (weight_l_.asDiagonal() * (so.h_g - jf.transpose() * e.jl + jf.transpose() * dpr_dl)) +
             dff_dl;
  }
  const MatrixXd ju = e.ju;
  const MatrixXd dq_dp = gain_u_.asDiagonal() * (ju.transpose() * (dlr_dp - dfc_dp));
  const MatrixXd dq_dl = gain_u_.asDiagonal() * (so.h_ul + ju.transpose() * (dlr_dl - so.f_lambda));
  const MatrixXd dq_du = gain_u_.asDiagonal() * (so.h_uu - ju.transpose() * ju);
  for (int i = 0; i < m; ++i) {
    if (barrier_.mode(i) != 0) continue;  // held: u_i' = 0
    for (int j = 0; j < 3; ++j) at(3 + n + i, j) = dq_dp(i, j);
    for (int j = 0; j < n; ++j) at(3 + n + i, 3 + j) = dq_dl(i, j);
    for (int j = 0; j < m; ++j) at(3 + n + i, 3 + n + j) = dq_du(i, j);
  }
  if (barrier_.cone_held()) {
    // The held cone's rows: d(rates)/dy = A dQ/dy + B du/dy, A = d(rates)/dQ and B = d(rates)/du on the cone's two
    // controls, by central differences of Barrier::rates (piecewise linear in Q, smooth in u).
    const int ir = barrier_.cone_roll(), ip = barrier_.cone_pitch(), idx[2] = {ir, ip};
    double u0[16], q0[16];
    const VectorXd q = gain_u_.asDiagonal() * (ju.transpose() * err);  // eq. (14), as rates() gives it
    std::copy(y + 3 + n, y + 3 + n + m, u0);
    std::copy(q.data(), q.data() + m, q0);
    Eigen::Matrix2d a, bm;
    for (int c = 0; c < 2; ++c) {
      double qa[16], qb[16], ua[16], ub[16], ra[16], rb[16];
      const double hq = 1e-7 * std::max(1.0, std::abs(q0[idx[c]])), hu = 1e-7;
      std::copy(q0, q0 + m, qa);
      std::copy(q0, q0 + m, qb);
      qa[idx[c]] += hq;
      qb[idx[c]] -= hq;
      barrier_.rates(u0, qa, ra);
      barrier_.rates(u0, qb, rb);
      for (int k = 0; k < 2; ++k) a(k, c) = (ra[idx[k]] - rb[idx[k]]) / (2.0 * hq);
      std::copy(u0, u0 + m, ua);
      std::copy(u0, u0 + m, ub);
      ua[idx[c]] += hu;
      ub[idx[c]] -= hu;
      barrier_.rates(ua, q0, ra);
      barrier_.rates(ub, q0, rb);
      for (int k = 0; k < 2; ++k) bm(k, c) = (ra[idx[k]] - rb[idx[k]]) / (2.0 * hu);
    }
    for (int k = 0; k < 2; ++k) {
      const int row = 3 + n + idx[k];
      for (int j = 0; j < dim; ++j) at(row, j) = 0.0;
      for (int c = 0; c < 2; ++c) {
        if (barrier_.mode(idx[c]) != 0) continue;
        for (int j = 0; j < 3; ++j) at(row, j) += a(k, c) * dq_dp(idx[c], j);
        for (int j = 0; j < n; ++j) at(row, 3 + j) += a(k, c) * dq_dl(idx[c], j);
        for (int j = 0; j < m; ++j) at(row, 3 + n + j) += a(k, c) * dq_du(idx[c], j);
        at(row, 3 + n + idx[c]) += bm(k, c);
      }
    }
  }
}

int VvaSystem::n_roots() const {
  return barrier_.n_roots() + n_regular_ + (has_contact() ? 1 : 0) + static_cast<int>(limits_.size()) +
         (arrival_ > 0.0 ? 1 : 0);
}

// Per bounded control two slots (bounds while free; the outward push while held), then the model's
// regularity conditions, then the clearance to the obstacles.
void VvaSystem::set_limits(const Vector3d& lower, const Vector3d& upper, double max_speed) {
  limits_.clear();
  for (int a = 0; a < 3; ++a) {
    if (std::isfinite(lower[a])) limits_.push_back({a, -1, lower[a]});
    if (std::isfinite(upper[a])) limits_.push_back({a, +1, upper[a]});
  }
  if (std::isfinite(max_speed)) limits_.push_back({3, +1, max_speed});
}

void VvaSystem::roots(double t, const double* y, double* g) const {
  const double* u = y + 3 + n_;
  if (barrier_.any_held()) {
    const AttractorRates r = rates(t, y);
    barrier_.roots(u, r.q.data(), g);
  } else {
    barrier_.roots(u, nullptr, g);
  }
  int k = barrier_.n_roots();
  const Eigen::Map<const VectorXd> lam(y + 3, n_);
  for (double v : model_->regularity(lam)) g[k++] = v;
  if (has_contact()) g[k++] = signed_distance(*obstacles_, {y[0], y[1], y[2]});
  for (const Limit& l : limits_) {
    if (l.axis < 3) {
      g[k++] = l.side * (l.value - y[l.axis]);  // positive inside the box
    } else {
      g[k++] = l.value - model_->global_velocity(lam).norm();  // positive below the ceiling
    }
  }
  if (arrival_ > 0.0) g[k++] = field_->arrival_distance(Eigen::Map<const Vector3d>(y)) - arrival_;
}

namespace {
VvaSystem probe(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                const std::vector<int>& held, const WindField* wind = nullptr) {
  const int m = model.n_control();
  if (!held.empty() && static_cast<int>(held.size()) != m)
    throw std::invalid_argument("probe: held has the wrong size");
  ControllerSettings free = c;
  free.u_min.resize(0);
  free.u_max.resize(0);
  VvaSystem s(model, field, nullptr, free);
  s.set_wind(wind);
  if (!held.empty()) s.barrier().set_modes(held);
  return s;
}
}  // namespace

double default_turn_speed(const VehicleModel& model, double k_lambda) {
  const int s = model.speed_index();
  if (s < 0 || !(k_lambda > 0.0)) return 0.0;
  for (int k : model.regularity_states())
    if (k == s) return 0.0;  // bounded away from v = 0: it never rests
  return kRestTurnGain / k_lambda;
}

VectorXd attractor_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                        const Vector3d& p, const VectorXd& lam, const VectorXd& u) {
  VectorXd y(3 + lam.size() + u.size());
  y << p, lam, u;
  return probe(model, field, c, {}).rates(0.0, y.data()).q;
}

VectorXd vva_rate(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                  const VectorXd& y, const std::vector<int>& held, const WindField* wind, double t) {
  if (y.size() != 3 + model.n_state() + model.n_control())
    throw std::invalid_argument("vva_rate: y has the wrong size");
  VectorXd d(y.size());
  probe(model, field, c, held, wind).rhs(t, y.data(), d.data());
  return d;
}

MatrixXd vva_jacobian(const VehicleModel& model, const ReferenceField& field, const ControllerSettings& c,
                      const VectorXd& y, const std::vector<int>& held, const WindField* wind, double t) {
  if (y.size() != 3 + model.n_state() + model.n_control())
    throw std::invalid_argument("vva_jacobian: y has the wrong size");
  MatrixXd j(y.size(), y.size());
  probe(model, field, c, held, wind).jacobian(t, y.data(), j.data());
  return j;
}

}  // namespace hpfvva
