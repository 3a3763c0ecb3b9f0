#include "hpfvva/models.hpp"

#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace hpfvva {
namespace {
// Derivative vectors live on the stack (up to 16 entries: no heap traffic in the right-hand side).
using Deriv = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 16, 1>;
using AD = Eigen::AutoDiffScalar<Deriv>;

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

  void evaluate(const double* lam, const double* u, ModelEvaluation& e) const override {
    const int n = n_state(), m = n_control();
    AD x[16], c[16], out[16];
    for (int i = 0; i < n; ++i) x[i] = AD(lam[i], n, i);
    self().g(x, out);
    e.jl.resize(3, n);
    for (int r = 0; r < 3; ++r) {
      e.g[r] = out[r].value();
      if (out[r].derivatives().size() == n) {
        e.jl.row(r) = out[r].derivatives().transpose();
      } else {
        e.jl.row(r).setZero();
      }
    }
    for (int i = 0; i < n; ++i) x[i] = AD(lam[i], Deriv::Zero(m));
    for (int i = 0; i < m; ++i) c[i] = AD(u[i], m, i);
    self().f(x, c, out);
    e.f.resize(n);
    e.ju.resize(n, m);
    for (int r = 0; r < n; ++r) {
      e.f[r] = out[r].value();
      if (out[r].derivatives().size() == m) {
        e.ju.row(r) = out[r].derivatives().transpose();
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
  out[0] = lam[0] * cos(lam[1]) * cos(lam[2]);
  out[1] = lam[0] * cos(lam[1]) * sin(lam[2]);
  out[2] = lam[0] * sin(lam[1]);
}
template <class T, class F>
void fixed_wing_dynamics(const T* lam, const F& ft, const F& fn, const F& sigma, double mass, double g, T* out) {
  using std::cos;
  using std::sin;
  out[0] = ft / mass - g * sin(lam[1]);
  out[1] = fn * cos(sigma) / (mass * lam[0]) - g * cos(lam[1]) / lam[0];
  out[2] = fn * sin(sigma) / (mass * lam[0] * cos(lam[1]));
}

// Eq. (6): the point-mass fixed-wing aircraft, controls F_T, F_N, sigma.
class FixedWing : public AutoDiffModel<FixedWing> {
 public:
  FixedWing(double mass, double g) : mass_(mass), g_(g) {
    if (!(mass > 0.0)) throw std::invalid_argument("params.mass: must be positive");
  }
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

 protected:
  double mass_, g_;
};

// Eq. (6)-(8): thrust T, angle of attack epsilon and bank sigma, with drag and lift from C_D, C_L, rho.
class FixedWingAero : public AutoDiffModel<FixedWingAero> {
 public:
  FixedWingAero(double mass, double g, double cd, double cl, double rho) : mass_(mass), g_(g), cd_(cd), cl_(cl), rho_(rho) {
    if (!(mass > 0.0)) throw std::invalid_argument("params.mass: must be positive");
  }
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

 private:
  double mass_, g_, cd_, cl_, rho_;
};

// Eq. (56) corrected (NOTES.md items 2-3): x' = v cos(phi) sin(theta), y' = v sin(phi) sin(theta),
// z' = v cos(theta); lambda = (v, theta, phi), lambda' = B u with B any 3 x m matrix.
class Spherical : public AutoDiffModel<Spherical> {
 public:
  explicit Spherical(MatrixXd b) : b_(std::move(b)) {
    if (b_.rows() != 3 || b_.cols() < 1 || b_.cols() > 16) {
      std::ostringstream msg;
      msg << "params.actuation: must be a 3 x m matrix (rows v, theta, phi; 1 <= m <= 16), got " << b_.rows() << " x " << b_.cols();
      throw std::invalid_argument(msg.str());
    }
  }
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
      msg << "params." << k << ": unknown parameter of model " << model << " (known:";
      for (const auto& info : known) msg << " " << info.name;
      if (matrix) msg << " actuation";
      msg << ")";
      throw std::invalid_argument(msg.str());
    }
  }
  if (!matrix && p.actuation.size() > 0) throw std::invalid_argument("params.actuation: model " + model + " has no actuation matrix");
}
}  // namespace

std::vector<ModelDescription> list_models() {
  return {
      {"fixed_wing", "point-mass fixed-wing aircraft, eq. (6); controls: force along and normal to the velocity, bank",
       {"v", "gamma", "psi"}, {"F_T", "F_N", "sigma"},
       {{"mass", 1.0, "mass M"}, {"g", 9.81, "gravity"}}},
      {"fixed_wing_aero",
       "fixed-wing aircraft with thrust, angle of attack and bank as controls, drag and lift from eq. (7)-(8)",
       {"v", "gamma", "psi"}, {"T", "epsilon", "sigma"},
       {{"mass", 1.0, "mass M"}, {"g", 9.81, "gravity"}, {"C_D", 0.02, "drag coefficient"},
        {"C_L", 0.1, "lift coefficient"}, {"rho", 1.0, "air density"}}},
      {"spherical",
       "spherical vehicle, eq. (56) corrected: lambda' = B u with params.actuation = B (3 x m, rows v, theta, phi); "
       "default B is the redundant 6-input matrix of eq. (57)",
       {"v", "theta", "phi"}, {"u1", "...", "um"},
       {}},
  };
}

std::shared_ptr<const VehicleModel> make_model(const std::string& name, const ModelParams& p) {
  for (const auto& d : list_models()) {
    if (d.name != name) continue;
    check_params(name, p, d.params, name == "spherical");
    if (name == "fixed_wing") return std::make_shared<FixedWing>(param(p, "mass", 1.0), param(p, "g", 9.81));
    if (name == "fixed_wing_aero")
      return std::make_shared<FixedWingAero>(param(p, "mass", 1.0), param(p, "g", 9.81), param(p, "C_D", 0.02),
                                             param(p, "C_L", 0.1), param(p, "rho", 1.0));
    return std::make_shared<Spherical>(p.actuation.size() ? p.actuation : paper_actuation());
  }
  std::ostringstream msg;
  msg << "unknown model '" << name << "' (known:";
  for (const auto& d : list_models()) msg << " " << d.name;
  msg << ")";
  throw std::invalid_argument(msg.str());
}

}  // namespace hpfvva
