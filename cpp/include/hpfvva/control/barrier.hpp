// The barrier control of eq. (15)-(18) on the box Omega_u of eq. (16). chi_i of eq. (17) is +-K on the
// boundary and 0 inside; with K >= max |Q| (eq. 45) its effect is to hold a control that reaches its bound
// while the attractor Q pushes it outward (chi_i = -Q_i there, so u_i' = 0) and to release it when Q turns
// inward. That limit is what is integrated: the switching times are roots that CVODE locates, so no bounded
// control ever leaves its bounds and no stiff +-K term enters the right-hand side.
#pragma once
#include <Eigen/Dense>
#include <vector>

namespace hpfvva {

class Barrier {
 public:
  // One entry per control; +-inf (or empty vectors) where unbounded.
  Barrier(const Eigen::VectorXd& u_min, const Eigen::VectorXd& u_max);
  // The gain reported for eq. (45) when none is given: 5% above the largest |Q_i| seen on bounded controls.
  static constexpr double kChosenGainMargin = 1.05;
  static double chosen_gain(double given, double max_abs_q_bounded) {
    return given > 0.0 ? given : kChosenGainMargin * max_abs_q_bounded;
  }

  const std::vector<int>& bounded() const { return bounded_; }
  bool active() const { return !bounded_.empty() || has_cone(); }
  int n_roots() const { return 2 * static_cast<int>(bounded_.size()) + (has_cone() ? 1 : 0); }
  // Contract v3, "Multirotor": a cone on the tilt of a multirotor, h(u) = cos(u_r) cos(u_p) - cos(tilt_max) >= 0
  // (the angle between body z and world z at most tilt_max), held as eq. (15)-(18) hold the box: while the cone
  // is free, h is a root function; on the cone with Q pushing outward (grad h . Q < 0) the rate is Q projected
  // onto the cone's tangent plane, and the push grad h . Q is the root function that releases it.
  void set_cone(int roll, int pitch, double tilt_max);
  bool has_cone() const { return cone_roll_ >= 0; }
  bool cone_held() const { return cone_held_; }
  int cone_roll() const { return cone_roll_; }
  int cone_pitch() const { return cone_pitch_; }
  double cone_value(const double* u) const;                // h(u)
  Eigen::Vector2d cone_gradient(const double* u) const;    // (dh/du_r, dh/du_p)
  // The rate of u, given Q: 0 for a control held at a box bound, Q otherwise, projected on a held cone.
  void rates(const double* u, const double* q, double* du) const;
  // Put (u_r, u_p) on the cone (scaled towards 0), where it lies outside.
  void onto_cone(double* u) const;
  static constexpr double kConePull = 10.0;  // 1/s: the rate at which a held cone pulls drift back onto h = 0

  // Per control: 0 free, +1 held at u_max, -1 held at u_min.
  int mode(int i) const { return mode_[i]; }
  const std::vector<int>& modes() const { return mode_; }
  double lower(int i) const { return u_min_[i]; }
  double upper(int i) const { return u_max_[i]; }

  // Eq. (15): u_i' = Q_i + chi_i, which is 0 while the control is held (use rates() where a cone may be held).
  double rate(int i, double q) const { return mode_[i] != 0 ? 0.0 : q; }
  // Whether any control is held (a box bound or the cone): the root functions then need Q.
  bool any_held() const {
    for (int m : mode_)
      if (m != 0) return true;
    return cone_held_;
  }
  // Root functions, two per bounded control: the distances to both bounds while free; the outward push
  // mode * Q_i while held (a root where it turns inward).
  void roots(const double* u, const double* q, double* g) const;
  // A control starting on its bound with Q pushing outward starts held.
  void start(const double* u, const double* q);
  // At every (re)start of the integrator (the first, noise steps, replans, field and wind changes): Q may have
  // jumped, and a root function that starts negative never crosses zero, so the sign of Q of every held control
  // is tested again (eq. 15-18: released when Q points inward) and a free control on its bound with Q pushing
  // outward is held. Returns the number of switches made.
  int restart(const double* u, const double* q);
  // At a root (info: CVODE's root flags for this barrier's slots): put a control that reached a bound exactly
  // on it and hold it if Q pushes outward (q_at(u) evaluates Q there); release a held control whose push turned.
  template <class QAt>
  void switch_at(const int* info, double* u, QAt&& q_at) {
    for (std::size_t b = 0; b < bounded_.size(); ++b) {
      const int i = bounded_[b];
      if (mode_[i] == 0 && (info[2 * b] || info[2 * b + 1])) {
        const int side = info[2 * b] ? +1 : -1;
        u[i] = side > 0 ? u_max_[i] : u_min_[i];
        if (side * q_at(u)[i] > 0.0) {
          mode_[i] = side;
          ++switches_;
        }
      } else if (mode_[i] != 0 && info[2 * b]) {
        mode_[i] = 0;
        ++switches_;
      }
    }
    if (has_cone() && info[2 * bounded_.size()]) {
      if (!cone_held_) {
        onto_cone(u);
        const auto q = q_at(u);
        if (cone_gradient(u).dot(Eigen::Vector2d(q[cone_roll_], q[cone_pitch_])) < 0.0) {
          cone_held_ = true;
          ++switches_;
        }
      } else {
        cone_held_ = false;
        ++switches_;
      }
    }
  }
  // Clamp column offset + i of every row into [u_min_i, u_max_i] (output rows never show rounding past a bound).
  void clamp(Eigen::MatrixXd& rows, int offset) const;
  // Holds and releases so far.
  long switches() const { return switches_; }
  // Whether any held control's Q points into the box (u_i' = 0 although eq. (15) would move it inward).
  bool held_inward(const double* q) const {
    for (int i : bounded_)
      if (mode_[i] * q[i] < 0.0) return true;
    return false;
  }
  // The cone held while Q points into it (grad h . Q > 0), at u.
  bool cone_held_inward(const double* u, const double* q) const {
    return cone_held_ && cone_gradient(u).dot(Eigen::Vector2d(q[cone_roll_], q[cone_pitch_])) > 0.0;
  }
  // Test hook: force the held pattern (size m), and the cone's.
  void set_modes(const std::vector<int>& modes) { mode_ = modes; }
  void set_cone_held(bool held) { cone_held_ = held; }

 private:
  Eigen::VectorXd u_min_, u_max_;
  std::vector<int> bounded_, mode_;
  long switches_ = 0;
  int cone_roll_ = -1, cone_pitch_ = -1;
  double cone_cos_ = 0.0;
  bool cone_held_ = false;
};

}  // namespace hpfvva
