// The reference velocity field of a solved harmonic potential: -grad V made continuous between nodes by
// tensor-product Catmull-Rom interpolation (C1 values, continuous gradient) of W = 1 - V.
#pragma once
#include <vector>

#include "hpfvva/planner/grid.hpp"
#include "hpfvva/numerics/xfloat.hpp"

namespace hpfvva {

// kExcluded: fitness beta = 0 (eq. 4), out of the problem; kStart: the start region of eq. (4), V = 1.
enum NodeKind : std::uint8_t { kFree = 0, kObstacle = 1, kGoal = 2, kUnreached = 3, kExcluded = 4, kStart = 5 };

// The goal's connected component: 1 at every goal node and at every free node joined to one through free nodes
// (breadth-first over the stencil's neighbours); 0 elsewhere.
std::vector<std::uint8_t> goal_component(const Grid& grid, const std::vector<std::uint8_t>& kind);

class HarmonicField {
 public:
  // w: W = 1 - V at every node (extended range); kind: NodeKind per node.
  HarmonicField(Grid grid, std::vector<XFloat> w, std::vector<std::uint8_t> kind, bool open_boundary);

  const Grid& grid() const { return grid_; }
  const std::vector<XFloat>& attraction() const { return w_; }
  const std::vector<std::uint8_t>& kind() const { return kind_; }
  bool open_boundary() const { return open_; }

  // Interpolated W at p and its gradient, both times 2^(-256 e) for the returned exponent e (the largest
  // node exponent of the stencil). Directions are invariant to that scale.
  struct Sample {
    double value = 0.0;
    Vec3 gradient{0.0, 0.0, 0.0};
    std::int64_t exponent = 0;
  };
  Sample sample(const Vec3& p) const;
  // Eq. (4) fixes V = 1 on a start region, where the gradient vanishes: inside it the direction is the
  // straight line to `exit`, the point of steepest ascent on its rim.
  void set_start_region(const Vec3& center, double radius, const Vec3& exit);
  // Unit vector of -grad V = grad W at p (over the first dims axes); false where the gradient vanishes.
  // With a conductivity (eq. (3) and (4)): the unit vector of the discrete flux sigma grad W instead, see
  // flux().
  bool direction(const Vec3& p, Vec3& out) const;
  // Eq. (3) and (4): the per-node conductivity the potential was solved with. From then on the field's
  // direction is that of the discrete flux, so that it has no false sinks at conductance jumps.
  void set_conductivity(std::vector<double> conductivity);
  bool has_conductivity() const { return !sigma_.empty(); }
  const std::vector<double>& conductivity() const { return sigma_; }
  // The start region of eq. (4) (set_start_region), for copying a field: has one, centre, radius, exit.
  bool has_start_region() const { return has_start_; }
  const Vec3& start_center() const { return start_center_; }
  double start_radius() const { return start_radius_; }
  const Vec3& start_exit() const { return start_exit_; }
  // The discrete flux at p (times 2^(-256 e), e returned): component k is the multilinear interpolation, over
  // the staggered lattice of k-faces, of F = c_e (W_b - W_a) / h on each edge (a, b) along k, c_e = 2 s_a s_b /
  // (s_a + s_b) the conductance the Laplacian used (zero flux beyond the grid). Across an interface the normal
  // flux is continuous, and between faces each component is a convex combination of face fluxes: it keeps
  // the sign they share, so no interpolated stationary point appears where the discrete flux has none.
  Vec3 flux(const Vec3& p, std::int64_t* exponent = nullptr) const;
  // V at each node in the paper's convention (1 - W, rounded to double).
  std::vector<double> potential() const;
  // ln W at each node (-inf where W = 0).
  std::vector<double> log_attraction() const;
  // Free nodes connected to the goal without a neighbour whose W exceeds theirs by more than
  // `tolerance` relative to `scale` (W itself when relative, 1 otherwise): no usable direction there.
  std::int64_t count_flat(double tolerance, bool relative) const;

 private:
  bool has_start_ = false;
  Vec3 start_center_{}, start_exit_{};
  double start_radius_ = 0.0;
  Grid grid_;
  std::vector<XFloat> w_;
  std::vector<std::uint8_t> kind_;
  bool open_;
  std::vector<double> sigma_;
};

}  // namespace hpfvva
