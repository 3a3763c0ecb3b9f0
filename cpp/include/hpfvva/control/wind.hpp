// The moving air a vehicle flies in (contract v2, "Wind"): every model moves as P' = G(lambda) + w(P, t) with
//   w(P, t) = mean + spatial(P) + gust(t).
// The spatial part is node-centred data interpolated by tensor-product Catmull-Rom, as the harmonic field is
// (C1 values, continuous gradient). The gusts are the MIL-F-8785C Dryden forms as a continuous process: the
// shaping filters are sampled exactly (a stationary Gauss-Markov recursion, seeded and reproducible) and the
// samples joined by Catmull-Rom in time, so the right-hand side CVODE sees is C1 between and across samples.
#pragma once
#include <Eigen/Dense>
#include <array>
#include <cstdint>
#include <vector>

namespace hpfvva {

struct DrydenSettings {
  double intensity = 0.0;      // sigma of every gust component (units of speed)
  double length_scale = 20.0;  // L (units of length), the same for the three components
  double airspeed = 1.0;       // V: the forms' time scale is L / V (frozen turbulence flown through at V)
  double period = 0.0;         // seconds between samples; 0: min(0.05, L / (20 V))
  std::uint64_t seed = 1;
  double t_end = 30.0;  // the samples cover [0, t_end]
  DrydenSettings() = default;
};

class WindField {
 public:
  explicit WindField(const Eigen::Vector3d& mean = Eigen::Vector3d::Zero());

  // Node-centred values on the lattice lower + spacing * index over the first `dims` axes (the other axes: the
  // same values at every coordinate); one array per component, C order (x slowest), at least 2 nodes per axis.
  // Throws SettingError("file", ...) on a bad shape or a non-finite value.
  void set_spatial(int dims, const Eigen::Vector3d& lower, const Eigen::Vector3d& spacing,
                   const std::array<std::int64_t, 3>& shape, std::vector<double> wx, std::vector<double> wy,
                   std::vector<double> wz);
  // Throws SettingError naming the setting (intensity, length_scale, airspeed, period, t_end) at fault.
  void set_turbulence(const DrydenSettings& settings);

  const Eigen::Vector3d& mean() const { return mean_; }
  bool has_spatial() const { return dims_ > 0; }
  bool has_turbulence() const { return !samples_.empty(); }
  const DrydenSettings& turbulence() const { return dryden_; }
  double sample_period() const { return period_; }
  // The gust's axes: longitudinal (along the mean wind's horizontal direction, x without one), lateral, vertical.
  const Eigen::Matrix3d& gust_axes() const { return axes_; }

  // What the controller may know: mean + spatial(P).
  Eigen::Vector3d known(const Eigen::Vector3d& p) const;
  // d known / dP (columns: d/dx, d/dy, d/dz).
  Eigen::Matrix3d known_gradient(const Eigen::Vector3d& p) const;
  // The Dryden gust at time t (zero without turbulence; held at the last sample beyond t_end).
  Eigen::Vector3d gust(double t) const;
  Eigen::Vector3d at(const Eigen::Vector3d& p, double t) const { return known(p) + gust(t); }
  // The largest |mean + spatial| over the spatial nodes (|mean| without them).
  double max_known_speed() const;
  // The gust samples (rows: sample k at t = k * period; columns: longitudinal, lateral, vertical).
  Eigen::MatrixXd gust_samples() const;

 private:
  Eigen::Vector3d mean_;
  int dims_ = 0;
  Eigen::Vector3d lower_ = Eigen::Vector3d::Zero(), spacing_ = Eigen::Vector3d::Ones();
  std::array<std::int64_t, 3> shape_{1, 1, 1};
  std::vector<double> w_[3];
  DrydenSettings dryden_;
  double period_ = 0.0;
  Eigen::Matrix3d axes_ = Eigen::Matrix3d::Identity();
  std::vector<Eigen::Vector3d> samples_;  // in the gust's axes
  void spatial(const Eigen::Vector3d& p, Eigen::Vector3d* value, Eigen::Matrix3d* gradient) const;
};

}  // namespace hpfvva
