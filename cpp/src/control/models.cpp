#include "hpfvva/control/models.hpp"

#include "hpfvva/errors.hpp"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/AutoDiff>

namespace hpfvva {
namespace {
// Derivative vectors live on the stack (up to 16 entries: no heap traffic in the right-hand side).
using Deriv = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 16, 1>;
using AD = Eigen::AutoDiffScalar<Deriv>;
// Nested (second-order) automatic differentiation over K variables (Eigen::Dynamic: up to 32): the
// derivatives of an Outer are Inner scalars whose own derivatives are the second derivatives. Stack storage.
template <int K>
struct Nested {
  static constexpr int kMax = K == Eigen::Dynamic ? 32 : K;
  using Inner = Eigen::AutoDiffScalar<Eigen::Matrix<double, K, 1, 0, kMax, 1>>;
  using Outer = Eigen::AutoDiffScalar<Eigen::Matrix<Inner, K, 1, 0, kMax, 1>>;
  // Variable i of k at value x.
  static Outer variable(double x, int k, int i) {
    typename Outer::DerType d(k);
    for (int j = 0; j < k; ++j) d[j] = Inner(j == i ? 1.0 : 0.0, Inner::DerType::Zero(k));
    return Outer(Inner(x, k, i), d);
  }
  // The Hessian of a scalar computed in Outer arithmetic.
  static void hessian(const Outer& s, int k, MatrixXd& h) {
    h.setZero(k, k);
    if (s.derivatives().size() != k) return;  // a constant
    for (int i = 0; i < k; ++i)
      if (s.derivatives()[i].derivatives().size() == k) h.row(i) = s.derivatives()[i].derivatives().transpose();
  }
};
constexpr int sum_sizes(int a, int b) { return a == Eigen::Dynamic || b == Eigen::Dynamic ? Eigen::Dynamic : a + b; }

// CRTP base: Derived supplies templated g(lam, out) and f(lam, u, out); Jacobians come from AutoDiff.
template <class Derived>
class AutoDiffModel : public VehicleModel {
 public:
  Vector3d global_velocity(const VectorXd& lam) const override {
    Vector3d out;
    self().g(lam.data(), out.data());
    return out;
  }
  VectorXd local_dynamics(const VectorXd& lam, const VectorXd& u) const override {
    VectorXd out(n_state());
    self().f(lam.data(), u.data(), out.data());
    return out;
  }
  MatrixXd state_jacobian(const VectorXd& lam) const override {  // eq. (10)
    const int n = n_state();
    std::vector<AD> x(n), out(3);
    for (int i = 0; i < n; ++i) x[i] = AD(lam[i], n, i);
    static_assert(Deriv::MaxRowsAtCompileTime == 16, "stack derivatives");
    self().g(x.data(), out.data());
    MatrixXd j(3, n);
    for (int r = 0; r < 3; ++r) {
      if (out[r].derivatives().size() == n) {
        j.row(r) = out[r].derivatives().transpose();
      } else {
        j.row(r).setZero();
      }
    }
    return j;
  }
  MatrixXd actuation_jacobian(const VectorXd& lam, const VectorXd& u) const override {  // eq. (12)
    const int n = n_state(), m = n_control();
    std::vector<AD> l(n), c(m), out(n);
    for (int i = 0; i < n; ++i) l[i] = AD(lam[i], Deriv::Zero(m));
    for (int i = 0; i < m; ++i) c[i] = AD(u[i], m, i);
    self().f(l.data(), c.data(), out.data());
    MatrixXd j(n, m);
    for (int r = 0; r < n; ++r) {
      if (out[r].derivatives().size() == m) {
        j.row(r) = out[r].derivatives().transpose();
      } else {
        j.row(r).setZero();
      }
    }
    return j;
  }

  void second_order(const double* lam, const double* u, const double* d, const double* e,
                    SecondOrderTerms& out) const override {
    constexpr int N = Derived::kStates, K = sum_sizes(Derived::kStates, Derived::kControls);
    using G2 = Nested<N>;
    using F2 = Nested<K>;
    const int n = n_state(), m = n_control(), k = n + m;
    {
      typename G2::Outer x[G2::kMax], g[3];
      for (int i = 0; i < n; ++i) x[i] = G2::variable(lam[i], n, i);
      self().g(x, g);
      G2::hessian(d[0] * g[0] + d[1] * g[1] + d[2] * g[2], n, out.h_g);
    }
    typename F2::Outer x[16], c[16], f[16];
    for (int i = 0; i < n; ++i) x[i] = F2::variable(lam[i], k, i);
    for (int i = 0; i < m; ++i) c[i] = F2::variable(u[i], k, n + i);
    self().f(x, c, f);
    out.f_lambda.setZero(n, n);
    typename F2::Outer s = e[0] * f[0];
    for (int r = 0; r < n; ++r) {
      if (r > 0) s += e[r] * f[r];
      if (f[r].derivatives().size() == k)
        for (int j = 0; j < n; ++j) out.f_lambda(r, j) = f[r].derivatives()[j].value();
    }
    MatrixXd h;
    F2::hessian(s, k, h);
    out.h_ul = h.block(n, 0, m, n);
    out.h_uu = h.block(n, n, m, m);
  }

  // G, F and both Jacobians in one pass. Derivative vectors have the model's compile-time sizes where it
  // has them (Derived::kStates, kControls), else a stack capacity of 16.
  void evaluate(const double* lam, const double* u, ModelEvaluation& e) const override {
    constexpr int N = Derived::kStates, M = Derived::kControls;
    using ADn = Eigen::AutoDiffScalar<Eigen::Matrix<double, N, 1, 0, (N == Eigen::Dynamic ? 16 : N), 1>>;
    using ADm = Eigen::AutoDiffScalar<Eigen::Matrix<double, M, 1, 0, (M == Eigen::Dynamic ? 16 : M), 1>>;
    constexpr int kMaxN = N == Eigen::Dynamic ? 16 : N, kMaxM = M == Eigen::Dynamic ? 16 : M;
    const int n = n_state(), m = n_control();
    ADn x[kMaxN], gout[3];
    for (int i = 0; i < n; ++i) x[i] = ADn(lam[i], n, i);
    self().g(x, gout);
    e.jl.resize(3, n);
    for (int r = 0; r < 3; ++r) {
      e.g[r] = gout[r].value();
      if (gout[r].derivatives().size() == n) {
        e.jl.row(r) = gout[r].derivatives().transpose();
      } else {
        e.jl.row(r).setZero();
      }
    }
    ADm l[kMaxN], c[kMaxM], fout[kMaxN];
    for (int i = 0; i < n; ++i) l[i] = ADm(lam[i], ADm::DerType::Zero(m));
    for (int i = 0; i < m; ++i) c[i] = ADm(u[i], m, i);
    self().f(l, c, fout);
    e.f.resize(n);
    e.ju.resize(n, m);
    for (int r = 0; r < n; ++r) {
      e.f[r] = fout[r].value();
      if (fout[r].derivatives().size() == m) {
        e.ju.row(r) = fout[r].derivatives().transpose();
      } else {
        e.ju.row(r).setZero();
      }
    }
  }

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

double param(const ModelParams& p, const char* name, double dflt) {
  auto it = p.scalars.find(name);
  return it == p.scalars.end() ? dflt : it->second;
}

// Eq. (6), shared by both fixed-wing models: P' = G(v, gamma, psi) and lambda' for given F_T, F_N, sigma.
template <class T>
void fixed_wing_velocity(const T* lam, T* out) {
  using std::cos;
  using std::sin;
  const T vc = lam[0] * cos(lam[1]);
  out[0] = vc * cos(lam[2]);
  out[1] = vc * sin(lam[2]);
  out[2] = lam[0] * sin(lam[1]);
}
template <class T, class F>
void fixed_wing_dynamics(const T* lam, const F& ft, const F& fn, const F& sigma, double mass, double g, T* out) {
  using std::cos;
  using std::sin;
  const T cg = cos(lam[1]), mv = mass * lam[0];
  out[0] = ft / mass - g * sin(lam[1]);
  out[1] = fn * cos(sigma) / mv - g * cg / lam[0];
  out[2] = fn * sin(sigma) / (mv * cg);
}

// Eq. (6): the point-mass fixed-wing aircraft, controls F_T, F_N, sigma.
class FixedWing : public AutoDiffModel<FixedWing> {
 public:
  FixedWing(double mass, double g) : mass_(mass), g_(g) {
    if (!(mass > 0.0)) throw SettingError("params.mass", "must be positive");
  }
  static constexpr int kStates = 3, kControls = 3;
  std::string name() const override { return "fixed_wing"; }
  int n_state() const override { return 3; }
  int n_control() const override { return 3; }
  std::vector<std::string> state_names() const override { return {"v", "gamma", "psi"}; }
  std::vector<std::string> control_names() const override { return {"F_T", "F_N", "sigma"}; }
  template <class T>
  void g(const T* lam, T* out) const {
    fixed_wing_velocity(lam, out);
  }
  template <class T, class U>
  void f(const T* lam, const U* u, T* out) const {
    fixed_wing_dynamics(lam, u[0], u[1], u[2], mass_, g_, out);
  }
  std::vector<double> regularity(const VectorXd& lam) const override { return {lam[0], std::cos(lam[1])}; }
  std::vector<std::string> regularity_names() const override { return {"v > 0", "|gamma| < pi/2"}; }
  std::vector<int> regularity_states() const override { return {0, 1}; }

 protected:
  double mass_, g_;
};

// Eq. (6)-(8): thrust T, angle of attack epsilon and bank sigma, with drag and lift from C_D, C_L, rho.
class FixedWingAero : public AutoDiffModel<FixedWingAero> {
 public:
  FixedWingAero(double mass, double g, double cd, double cl, double rho)
      : mass_(mass), g_(g), cd_(cd), cl_(cl), rho_(rho) {
    if (!(mass > 0.0)) throw SettingError("params.mass", "must be positive");
  }
  static constexpr int kStates = 3, kControls = 3;
  std::string name() const override { return "fixed_wing_aero"; }
  int n_state() const override { return 3; }
  int n_control() const override { return 3; }
  std::vector<std::string> state_names() const override { return {"v", "gamma", "psi"}; }
  std::vector<std::string> control_names() const override { return {"T", "epsilon", "sigma"}; }
  template <class T>
  void g(const T* lam, T* out) const {
    fixed_wing_velocity(lam, out);
  }
  template <class T, class U>
  void f(const T* lam, const U* u, T* out) const {
    using std::cos;
    using std::sin;
    const T q = 0.5 * rho_ * lam[0] * lam[0];
    const T ft = u[0] * cos(u[1]) - cd_ * q;  // eq. (7), (8)
    const T fn = u[0] * sin(u[1]) + cl_ * q;
    fixed_wing_dynamics(lam, ft, fn, T(u[2]), mass_, g_, out);
  }
  std::vector<double> regularity(const VectorXd& lam) const override { return {lam[0], std::cos(lam[1])}; }
  std::vector<std::string> regularity_names() const override { return {"v > 0", "|gamma| < pi/2"}; }
  std::vector<int> regularity_states() const override { return {0, 1}; }

 private:
  double mass_, g_, cd_, cl_, rho_;
};

// Eq. (56) corrected (docs/paper.md, pitfalls 2-3): x' = v cos(phi) sin(theta), y' = v sin(phi) sin(theta),
// z' = v cos(theta); lambda = (v, theta, phi), lambda' = B u with B any 3 x m matrix.
class Spherical : public AutoDiffModel<Spherical> {
 public:
  explicit Spherical(MatrixXd b) : b_(std::move(b)) {
    if (b_.rows() != 3 || b_.cols() < 1 || b_.cols() > 16) {
      std::ostringstream msg;
      msg << "must be a 3 x m matrix (rows v, theta, phi; 1 <= m <= 16), got " << b_.rows() << " x " << b_.cols();
      throw SettingError("params.actuation", msg.str());
    }
  }
  static constexpr int kStates = 3, kControls = Eigen::Dynamic;
  std::string name() const override { return "spherical"; }
  int n_state() const override { return 3; }
  int n_control() const override { return static_cast<int>(b_.cols()); }
  std::vector<std::string> state_names() const override { return {"v", "theta", "phi"}; }
  std::vector<std::string> control_names() const override {
    std::vector<std::string> out;
    for (int i = 0; i < b_.cols(); ++i) out.push_back("u" + std::to_string(i + 1));
    return out;
  }
  template <class T>
  void g(const T* lam, T* out) const {
    using std::cos;
    using std::sin;
    out[0] = lam[0] * cos(lam[2]) * sin(lam[1]);
    out[1] = lam[0] * sin(lam[2]) * sin(lam[1]);
    out[2] = lam[0] * cos(lam[1]);
  }
  template <class T, class U>
  void f(const T* /*lam*/, const U* u, T* out) const {
    for (int r = 0; r < 3; ++r) {
      T acc = T(0.0) * u[0];
      for (int c = 0; c < b_.cols(); ++c) acc += b_(r, c) * u[c];
      out[r] = acc;
    }
  }

 private:
  MatrixXd b_;
};

// Contract v3, "Multirotor": lambda = v (world frame, z up), u = (thrust in units of m g, roll, pitch[, yaw_rate]);
// F(lambda, u) = T g R(roll, pitch, yaw) e3 - g e3 - D v, with R = Rz(yaw) Ry(pitch) Rx(roll) (the aerospace ZYX
// order) and D = diag(drag). G(lambda) = v, so J_lambda = [I 0]: no singular set. With params.yaw = "control" the
// yaw is a fourth state, yaw' = yaw_rate; otherwise held at params.yaw. Wind enters as airspeed drag, + D w.
class Multirotor : public AutoDiffModel<Multirotor> {
 public:
  Multirotor(double mass, double g, Vector3d drag, double thrust_min, double thrust_max, double tilt_max, double yaw,
             bool yaw_control)
      : mass_(mass), g_(g), drag_(drag), thrust_min_(thrust_min), thrust_max_(thrust_max), tilt_max_(tilt_max),
        yaw_(yaw), yaw_control_(yaw_control) {
    if (!(mass > 0.0) || !std::isfinite(mass)) throw SettingError("params.mass", "must be positive");
    if (!(g > 0.0) || !std::isfinite(g)) throw SettingError("params.g", "must be positive");
    for (int k = 0; k < 3; ++k)
      if (!(drag[k] >= 0.0) || !std::isfinite(drag[k])) throw SettingError("params.drag", "must be finite and >= 0");
    // The thrust stays above 0 (the attitude, and so the direction of the thrust, is lost at T = 0).
    if (!(thrust_min > 0.0) || !std::isfinite(thrust_min))
      throw SettingError("params.thrust_min", "must be positive (at zero thrust the attitude does not act)");
    if (!(thrust_max > thrust_min) || !std::isfinite(thrust_max))
      throw SettingError("params.thrust_max", "must be finite and exceed thrust_min");
    if (!(tilt_max > 0.0 && tilt_max < 0.5 * M_PI))
      throw SettingError("params.tilt_max", "must lie in (0, pi/2) radians");
    if (!std::isfinite(yaw)) throw SettingError("params.yaw", "must be a finite number or \"control\"");
  }
  static constexpr int kStates = Eigen::Dynamic, kControls = Eigen::Dynamic;
  std::string name() const override { return "multirotor"; }
  int n_state() const override { return yaw_control_ ? 4 : 3; }
  int n_control() const override { return yaw_control_ ? 4 : 3; }
  std::vector<std::string> state_names() const override {
    if (yaw_control_) return {"vx", "vy", "vz", "yaw"};
    return {"vx", "vy", "vz"};
  }
  std::vector<std::string> control_names() const override {
    if (yaw_control_) return {"thrust", "roll", "pitch", "yaw_rate"};
    return {"thrust", "roll", "pitch"};
  }
  template <class T>
  void g(const T* lam, T* out) const {
    for (int k = 0; k < 3; ++k) out[k] = lam[k];
  }
  template <class T, class U>
  void f(const T* lam, const U* u, T* out) const {
    using std::cos;
    using std::sin;
    const U cr = cos(u[1]), sr = sin(u[1]), cp = cos(u[2]), sp = sin(u[2]);
    const U tg = u[0] * g_;
    if (yaw_control_) {
      const T cy = cos(lam[3]), sy = sin(lam[3]);
      out[0] = tg * (cy * sp * cr + sy * sr) - drag_[0] * lam[0];
      out[1] = tg * (sy * sp * cr - cy * sr) - drag_[1] * lam[1];
      out[3] = T(u[3]);
    } else {
      const double cy = std::cos(yaw_), sy = std::sin(yaw_);
      out[0] = tg * (cy * sp * cr + sy * sr) - drag_[0] * lam[0];
      out[1] = tg * (sy * sp * cr - cy * sr) - drag_[1] * lam[1];
    }
    out[2] = tg * cp * cr - g_ - drag_[2] * lam[2];
  }
  int speed_index() const override { return -1; }
  bool airspeed_drag() const override { return true; }
  Vector3d drag() const override { return drag_; }
  bool tilt_cone(int& roll, int& pitch, double& tilt_max) const override {
    roll = 1;
    pitch = 2;
    tilt_max = tilt_max_;
    return true;
  }
  void default_bounds(VectorXd& lo, VectorXd& hi) const override {
    constexpr double inf = std::numeric_limits<double>::infinity();
    lo = VectorXd::Constant(n_control(), -inf);
    hi = VectorXd::Constant(n_control(), inf);
    lo[0] = thrust_min_;
    hi[0] = thrust_max_;
  }
  VectorXd hover_control() const override {
    VectorXd u = VectorXd::Zero(n_control());
    u[0] = 1.0;
    return u;
  }
  double mass() const { return mass_; }

 private:
  double mass_, g_;
  Vector3d drag_;
  double thrust_min_, thrust_max_, tilt_max_, yaw_;
  bool yaw_control_;
};

MatrixXd paper_actuation() {  // eq. (57)
  MatrixXd b(3, 6);
  b << 1, 0, 0, 1, 0, 0,  //
      0, 1, 1, 0, 1, 0,   //
      0, 1, 0, 1, 0, 1;
  return b;
}

void check_params(const std::string& model, const ModelParams& p, const std::vector<ParamInfo>& known, bool matrix) {
  for (const auto& [k, v] : p.scalars) {
    bool ok = false;
    for (const auto& info : known) ok = ok || info.name == k;
    if (!ok) {
      std::ostringstream msg;
      msg << "unknown parameter of model " << model << " (known:";
      for (const auto& info : known) msg << " " << info.name;
      if (matrix) msg << " actuation";
      msg << ")";
      throw SettingError("params." + k, msg.str());
    }
  }
  if (!matrix && p.actuation.size() > 0)
    throw SettingError("params.actuation", "model " + model + " has no actuation matrix");
}
}  // namespace

void VehicleModel::set_flight_envelope(double stall_speed, double loiter_radius) {
  if (!(stall_speed >= 0.0) || !std::isfinite(stall_speed))
    throw SettingError("params.v_min", "must be a finite number >= 0");
  if (!(loiter_radius >= 0.0) || !std::isfinite(loiter_radius))
    throw SettingError("params.loiter_radius", "must be a finite number >= 0");
  stall_speed_ = stall_speed;
  loiter_radius_ = loiter_radius;
}

std::vector<ModelDescription> list_models() {
  return {
      {"fixed_wing",
       "point-mass fixed-wing aircraft, eq. (6); controls: force along and normal to the velocity, bank",
       {"v", "gamma", "psi"},
       {"F_T", "F_N", "sigma"},
       {{"mass", 1.0, "mass M"},
        {"g", 9.81, "gravity"},
        {"v_min", 0.3, "stall speed: the reference never asks for less"},
        {"loiter_radius", 0.0, "radius of the loiter circle at a goal (0: half of goal_tolerance)"}}},
      {"fixed_wing_aero",
       "fixed-wing aircraft with thrust, angle of attack and bank as controls, drag and lift from eq. (7)-(8)",
       {"v", "gamma", "psi"},
       {"T", "epsilon", "sigma"},
       {{"mass", 1.0, "mass M"},
        {"g", 9.81, "gravity"},
        {"C_D", 0.02, "drag coefficient"},
        {"C_L", 0.1, "lift coefficient"},
        {"rho", 1.0, "air density"},
        {"v_min", 0.3, "stall speed: the reference never asks for less"},
        {"loiter_radius", 0.0, "radius of the loiter circle at a goal (0: half of goal_tolerance)"}}},
      {"multirotor",
       "multirotor (contract v3): lambda = (vx, vy, vz) in the world frame, z up; controls thrust (units of m g), "
       "roll, pitch (radians; ZYX), and yaw_rate with params.yaw = \"control\"; F = T g R e3 - g e3 - D (v - w)",
       {"vx", "vy", "vz"},
       {"thrust", "roll", "pitch"},
       {{"mass", 1.0, "mass (kg): for the plants and the setpoints; F is per unit mass"},
        {"g", 9.81, "gravity"},
        {"drag_x", 0.25, "linear drag along x (1/s); the scenario's params.drag = [dx, dy, dz]"},
        {"drag_y", 0.25, "linear drag along y (1/s)"},
        {"drag_z", 0.2, "linear drag along z (1/s)"},
        {"thrust_min", 0.2, "least thrust (units of m g), held by the barrier; must be > 0"},
        {"thrust_max", 2.0, "largest thrust (units of m g), held by the barrier"},
        {"tilt_max", 0.6, "largest tilt (rad): a cone on the angle between body z and world z, held by the barrier"},
        {"yaw", 0.0, "yaw held (rad)"},
        {"yaw_control", 0.0, "1: yaw a state and yaw_rate a fourth control (the scenario's params.yaw = \"control\")"}}},
      {"spherical",
       "spherical vehicle, eq. (56) corrected: lambda' = B u with params.actuation = B (3 x m, rows v, theta, phi); "
       "default B is the redundant 6-input matrix of eq. (57)",
       {"v", "theta", "phi"},
       {"u1", "...", "um"},
       {}},
  };
}

std::shared_ptr<const VehicleModel> make_model(const std::string& name, const ModelParams& p) {
  for (const auto& d : list_models()) {
    if (d.name != name) continue;
    check_params(name, p, d.params, name == "spherical");
    std::shared_ptr<VehicleModel> model;
    if (name == "fixed_wing") {
      model = std::make_shared<FixedWing>(param(p, "mass", 1.0), param(p, "g", 9.81));
    } else if (name == "multirotor") {
      const double yc = param(p, "yaw_control", 0.0);
      if (yc != 0.0 && yc != 1.0) throw SettingError("params.yaw_control", "must be 0 or 1");
      return std::make_shared<Multirotor>(
          param(p, "mass", 1.0), param(p, "g", 9.81),
          Vector3d(param(p, "drag_x", 0.25), param(p, "drag_y", 0.25), param(p, "drag_z", 0.2)),
          param(p, "thrust_min", 0.2), param(p, "thrust_max", 2.0), param(p, "tilt_max", 0.6), param(p, "yaw", 0.0),
          yc == 1.0);
    } else if (name == "fixed_wing_aero") {
      model = std::make_shared<FixedWingAero>(param(p, "mass", 1.0), param(p, "g", 9.81), param(p, "C_D", 0.02),
                                              param(p, "C_L", 0.1), param(p, "rho", 1.0));
    }
    if (model) {
      model->set_flight_envelope(param(p, "v_min", 0.3), param(p, "loiter_radius", 0.0));
      return model;
    }
    return std::make_shared<Spherical>(p.actuation.size() ? p.actuation : paper_actuation());
  }
  std::ostringstream msg;
  msg << "unknown model '" << name << "' (known:";
  for (const auto& d : list_models()) msg << " " << d.name;
  msg << ")";
  throw SettingError("model", msg.str());
}

}  // namespace hpfvva
