#include "hpfvva/planner/problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <utility>

#include "hpfvva/errors.hpp"
#include "hpfvva/planner/multigrid.hpp"

namespace hpfvva {
namespace {

double distance(const Vec3& a, const Vec3& b, int dims) {
  double s = 0.0;
  for (int k = 0; k < dims; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

std::array<std::int64_t, 3> strides(const Grid& g) { return {g.shape[1] * g.shape[2], g.shape[2], 1}; }

// Eq. (1): the outer boundary is an obstacle unless it is open.
class HarmonicProblem : public Problem {
 public:
  using Problem::Problem;
  ProblemType type() const override { return ProblemType::harmonic; }
  void mark(std::vector<std::uint8_t>& kind) const override {
    const Grid& g = st_.grid;
    if (st_.open_boundary) return;
    // The grid's faces only: a row of the last axis lies on the boundary whole when its first two indices do,
    // else only its two ends do (3-D).
    for (std::int64_t i0 = 0; i0 < g.shape[0]; ++i0)
      for (std::int64_t i1 = 0; i1 < g.shape[1]; ++i1) {
        const bool edge = i0 == 0 || i0 == g.shape[0] - 1 || i1 == 0 || i1 == g.shape[1] - 1;
        const std::int64_t row = g.index(i0, i1, 0), last = g.shape[2] - 1;
        if (edge || g.dims < 3) {
          if (edge)
            for (std::int64_t i2 = 0; i2 <= last; ++i2) kind[row + i2] = kObstacle;
          continue;
        }
        kind[row] = kind[row + last] = kObstacle;
      }
  }
  std::vector<double> conductivity(const std::vector<std::uint8_t>&, PlanResult&) const override { return {}; }
};

// grad W = -grad V at node i by central differences of W (one-sided at the grid's edge), in the node's own
// scale (a common power of two: directions are what the callers use).
Vec3 node_gradient(const Grid& g, const std::vector<XFloat>& w, std::int64_t i) {
  const auto stride = strides(g);
  const Index3 a = g.unravel(i);
  std::int64_t emax = w[i].e;
  std::int64_t lo[3], hi[3];
  for (int k = 0; k < g.dims; ++k) {
    lo[k] = a[k] > 0 ? i - stride[k] : i;
    hi[k] = a[k] + 1 < g.shape[k] ? i + stride[k] : i;
    emax = std::max({emax, w[lo[k]].e, w[hi[k]].e});
  }
  Vec3 grad{0.0, 0.0, 0.0};
  for (int k = 0; k < g.dims; ++k) grad[k] = w[hi[k]].relative(emax) - w[lo[k]].relative(emax);
  return grad;
}

// Forward (1) where -grad V . Lambda = grad W . Lambda > 0 at the node.
std::vector<std::uint8_t> forward_flags(const Grid& g, const std::vector<XFloat>& w,
                                        const std::vector<std::int64_t>& nodes, const std::vector<Vec3>& dirs) {
  std::vector<std::uint8_t> out(nodes.size());
  for (std::size_t q = 0; q < nodes.size(); ++q) {
    const Vec3 grad = node_gradient(g, w, nodes[q]);
    double dot = 0.0;
    for (int k = 0; k < g.dims; ++k) dot += grad[k] * dirs[q][k];
    out[q] = dot > 0.0;
  }
  return out;
}

// Eq. (3): the harmonic problem whose conductivity in the regions Omega' depends on the solution.
class DirectionalProblem : public HarmonicProblem {
 public:
  using HarmonicProblem::HarmonicProblem;
  ProblemType type() const override { return ProblemType::directional; }

  std::vector<double> conductivity(const std::vector<std::uint8_t>& kind, PlanResult& res) const override {
    // The smallest conductance 2 s_b s_f / (s_b + s_f) must stay a normal double, or edges vanish from the
    // matrix (a changed sparsity pattern) and the problem silently splits.
    constexpr double kMinSigma = 1e-150, kMaxSigma = 1e150;
    for (const auto& [name, value] : {std::pair<const char*, double>{"sigma_forward", st_.sigma_forward},
                                      std::pair<const char*, double>{"sigma_backward", st_.sigma_backward}})
      if (!(value >= kMinSigma && value <= kMaxSigma)) {
        std::ostringstream msg;
        msg << "must lie in [1e-150, 1e150] (the conductances must stay normal doubles), got " << value;
        throw SettingError(name, msg.str());
      }
    const Grid& g = st_.grid;
    std::vector<double> cond(g.size(), 1.0);
    nodes_.clear();
    dirs_.clear();
    for (std::int64_t i = 0; i < g.size(); ++i) {
      if (kind[i] != kFree && kind[i] != kGoal) continue;
      const Vec3 p = g.node(i);
      for (const auto& r : st_.regions)
        if (r.shape->signed_distance(p) <= g.tie()) {  // on its edge: inside
          nodes_.push_back(i);
          dirs_.push_back(r.direction);
          cond[i] = st_.sigma_forward;
          break;
        }
    }
    res.directional.nodes = static_cast<std::int64_t>(nodes_.size());
    return cond;
  }

  // Fixed-point iteration on the forward/backward pattern; each step only refactors (direct: the sparsity
  // pattern is fixed because sigma > 0) or sets up again and starts from the last solution (multigrid). Stops
  // when the pattern repeats itself (settled), when it returns to an earlier pattern (a cycle), or after the
  // iteration limit.
  void iterate(std::vector<double>& cond, const Resolve& resolve, std::vector<XFloat>& w,
               PlanResult& res) const override {
    if (nodes_.empty()) return;
    const Grid& g = st_.grid;
    DirectionalReport& rep = res.directional;
    std::vector<std::vector<std::uint8_t>> history;
    std::vector<std::uint8_t> current(nodes_.size(), 1);
    rep.status = DirectionalStatus::not_settled;
    for (int it = 1; it <= st_.max_directional_iterations; ++it) {
      const std::vector<std::uint8_t> flags = forward_flags(g, w, nodes_, dirs_);
      std::int64_t changed = 0;
      Vec3 lo{0.0, 0.0, 0.0}, hi{0.0, 0.0, 0.0};
      for (std::size_t q = 0; q < flags.size(); ++q) {
        if (flags[q] == current[q]) continue;
        const Vec3 x = g.node(nodes_[q]);
        for (int k = 0; k < 3; ++k) {
          lo[k] = changed == 0 ? x[k] : std::min(lo[k], x[k]);
          hi[k] = changed == 0 ? x[k] : std::max(hi[k], x[k]);
        }
        ++changed;
      }
      rep.iterations = it;
      if (changed == 0) {
        rep.status = DirectionalStatus::settled;
        break;
      }
      history.push_back(current);
      for (std::size_t h = 0; h < history.size(); ++h)
        if (history[h] == flags) {
          rep.status = DirectionalStatus::cycle;
          rep.period = static_cast<int>(history.size() - h);
        }
      rep.changed = changed;
      rep.changed_lower = lo;
      rep.changed_upper = hi;
      if (rep.status == DirectionalStatus::cycle) break;
      current = flags;
      for (std::size_t q = 0; q < nodes_.size(); ++q)
        cond[nodes_[q]] = flags[q] ? st_.sigma_forward : st_.sigma_backward;  // sigma_d of eq. (3)
      std::vector<XFloat> next = resolve(cond, w);
      double change = 0.0;
      for (std::size_t i = 0; i < w.size(); ++i)
        if (w[i].m != 0.0 && next[i].m != 0.0)
          change = std::max(change, std::abs(std::expm1(next[i].log() - w[i].log())));
      rep.change = change;
      w = std::move(next);
    }
    rep.backward = 0;
    for (auto f : current) rep.backward += f == 0;
  }

 private:
  mutable std::vector<std::int64_t> nodes_;
  mutable std::vector<Vec3> dirs_;
};

// The drift planner: eq. (1)'s boundary data, div(Sigma grad V) = 0 with Sigma = diag(sigma_1 .. sigma_dims) per
// node, sigma_k = exp(gain w_k d_k / speed) for the flow direction d = grad W / |grad W| (W = 1 - V) at the node.
// Each iterate is a Laplacian with positive edge weights, so the discrete maximum principle holds for whatever
// sigma the iteration stops at: no free node is a local minimum of V, and every free node connected to the goal
// descends to it. The iteration is relaxed (ln sigma moves half-way to its target each step).
class DriftProblem : public HarmonicProblem {
 public:
  using HarmonicProblem::HarmonicProblem;
  ProblemType type() const override { return ProblemType::drift; }

  std::vector<double> conductivity(const std::vector<std::uint8_t>& kind, PlanResult& res) const override {
    const Grid& g = st_.grid;
    kinds_ = kind;
    if (!(st_.drift_gain >= 0.0) || !std::isfinite(st_.drift_gain))
      throw SettingError("drift_gain", "must not be negative");
    if (!(st_.drift_speed > 0.0) || !std::isfinite(st_.drift_speed))
      throw SettingError("drift_speed", "must be positive (the field's speed)");
    if (static_cast<std::int64_t>(st_.drift_wind.size()) != 3 * g.size())
      throw SettingError("drift_wind", "must hold the wind at every grid node (3 values per node)");
    double wind_max = 0.0;
    for (double v : st_.drift_wind) {
      if (!std::isfinite(v)) throw SettingError("drift_wind", "the wind must be finite");
      wind_max = std::max(wind_max, std::abs(v));
    }
    // sigma_k = exp(drift_gain w_k d_k / speed) lies in [exp(-X), exp(X)], X = drift_gain |w|max / speed: beyond
    // X = 345 the conductances leave the normal doubles (1e-150 .. 1e150), edges vanish from the matrix and the
    // problem splits. Refused before the first solve, with the numbers that make X.
    constexpr double kMaxExponent = 345.0;
    const double exponent = st_.drift_gain * wind_max / st_.drift_speed;
    if (!(exponent <= kMaxExponent)) {
      std::ostringstream msg;
      msg << "drift_gain x |wind|max / speed = " << st_.drift_gain << " x " << wind_max << " / " << st_.drift_speed
          << " = " << exponent << " exceeds " << kMaxExponent
          << " (the conductances exp(+-that) must stay normal doubles)";
      throw SettingError("drift_gain", msg.str());
    }
    res.drift.status = DirectionalStatus::settled;
    if (st_.drift_gain == 0.0) return {};  // eq. (1) exactly
    return std::vector<double>(static_cast<std::size_t>(g.dims * g.size()), 1.0);
  }

  void iterate(std::vector<double>& cond, const Resolve& resolve, std::vector<XFloat>& w,
               PlanResult& res) const override {
    if (cond.empty()) return;
    const Grid& g = st_.grid;
    const std::int64_t n = g.size();
    const std::vector<std::uint8_t>& kind = kinds_;
    DriftReport& rep = res.drift;
    rep.status = DirectionalStatus::not_settled;
    std::vector<double> target(cond.size(), 1.0);
    for (int it = 1; it <= st_.max_drift_iterations; ++it) {
      rep.iterations = it;
      double change = 0.0;
      for (std::int64_t i = 0; i < n; ++i) {
        if (kind[i] != kFree) continue;
        const Vec3 grad = node_gradient(g, w, i);
        double norm = 0.0;
        for (int k = 0; k < g.dims; ++k) norm += grad[k] * grad[k];
        norm = std::sqrt(norm);
        for (int k = 0; k < g.dims; ++k) {
          const double d = norm > 0.0 ? grad[k] / norm : 0.0;
          const double t = std::exp(st_.drift_gain * st_.drift_wind[3 * i + k] * d / st_.drift_speed);
          target[k * n + i] = t;
          change = std::max(change, std::abs(std::log(t) - std::log(cond[k * n + i])));
        }
      }
      rep.change = change;
      if (change <= st_.drift_tolerance) {
        rep.status = DirectionalStatus::settled;
        break;
      }
      if (it == st_.max_drift_iterations) break;
      for (std::size_t q = 0; q < cond.size(); ++q) cond[q] = std::sqrt(cond[q] * target[q]);  // relaxed
      w = resolve(cond, w);
    }
    rep.sigma_min = *std::min_element(cond.begin(), cond.end());
    rep.sigma_max = *std::max_element(cond.begin(), cond.end());
  }

 private:
  mutable std::vector<std::uint8_t> kinds_;  // the node kinds, from conductivity()
};

// Eq. (4): beta as the conductivity, V = 1 on the start region, zero flux on the outer boundary.
class WeightedProblem : public Problem {
 public:
  using Problem::Problem;
  ProblemType type() const override { return ProblemType::weighted; }
  bool zero_flux() const override { return true; }
  double start_radius() const override {
    return st_.start_radius > 0.0 ? st_.start_radius : 2.0 * st_.grid.spacing;  // default: two grid cells
  }

  void mark(std::vector<std::uint8_t>& kind) const override {
    const Grid& g = st_.grid;
    const std::int64_t n = g.size();
    if (static_cast<std::int64_t>(st_.fitness.size()) != n)
      throw SettingError("fitness", "must have one value per grid node");
    for (std::int64_t i = 0; i < n; ++i) {
      if (!(st_.fitness[i] >= 0.0 && st_.fitness[i] <= 1.0)) throw SettingError("fitness", "must lie in [0, 1]");
      if (kind[i] == kFree && st_.fitness[i] == 0.0) kind[i] = kExcluded;
    }
    std::int64_t start_nodes = 0;
    for (std::int64_t i = 0; i < n; ++i)
      if (kind[i] == kFree && distance(g.node(i), st_.start, g.dims) <= start_radius() + g.tie()) {
        kind[i] = kStart;
        ++start_nodes;
      }
    if (start_nodes == 0)
      throw SettingError("start_radius", "the start region (radius " + std::to_string(start_radius()) +
                                             ") holds no free grid node; increase start_radius or refine the "
                                             "resolution");
  }

  // Connected when a start-region node touches a node of the goal's component.
  bool start_connected(const std::vector<std::uint8_t>& kind, bool) const override {
    const Grid& g = st_.grid;
    const auto stride = strides(g);
    for (std::int64_t i = 0; i < g.size(); ++i) {
      if (kind[i] != kStart) continue;
      const Index3 a = g.unravel(i);
      for (int k = 0; k < g.dims; ++k)
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          const std::int64_t c = a[k] + sgn;
          if (c < 0 || c >= g.shape[k]) continue;
          const auto nb = kind[i + sgn * stride[k]];
          if (nb == kFree || nb == kGoal) return true;
        }
    }
    return false;
  }

  std::vector<double> conductivity(const std::vector<std::uint8_t>& kind, PlanResult&) const override {
    std::vector<double> cond = st_.fitness;  // beta; beta = 0 nodes carry no edge
    for (std::size_t i = 0; i < cond.size(); ++i)
      if (kind[i] == kExcluded) cond[i] = 0.0;
    return cond;
  }

  // Excluded (beta = 0) nodes take their free neighbours' mean, two layers deep, so that the interpolated
  // gradient next to them is one-sided (zero normal flux) instead of crossing into them. Then the exit of the
  // start region: its rim node of largest W (steepest ascent from the start).
  void finish(const std::vector<std::uint8_t>& kind, std::vector<XFloat>& w) const override {
    const Grid& g = st_.grid;
    const std::int64_t n = g.size();
    const auto stride = strides(g);
    std::vector<std::uint8_t> filled(n, 0);
    for (std::int64_t i = 0; i < n; ++i) filled[i] = kind[i] != kExcluded;
    for (int layer = 0; layer < 2; ++layer) {
      std::vector<std::pair<std::int64_t, XFloat>> updates;
      for (std::int64_t i = 0; i < n; ++i) {
        if (filled[i]) continue;
        const Index3 a = g.unravel(i);
        std::vector<const XFloat*> nb;
        for (int k = 0; k < g.dims; ++k)
          for (int sgn = -1; sgn <= 1; sgn += 2) {
            const std::int64_t c = a[k] + sgn;
            if (c >= 0 && c < g.shape[k] && filled[i + sgn * stride[k]] && kind[i + sgn * stride[k]] != kObstacle)
              nb.push_back(&w[i + sgn * stride[k]]);
          }
        if (nb.empty()) continue;
        XFloat acc;
        for (const XFloat* v : nb) acc.add(*v);
        updates.emplace_back(i, acc.scaled(1.0 / static_cast<double>(nb.size())));
      }
      for (const auto& [i, v] : updates) {
        w[i] = v;
        filled[i] = 1;
      }
    }
    exit_ = st_.start;
    double best = -std::numeric_limits<double>::infinity();
    for (std::int64_t i = 0; i < n; ++i) {
      if (kind[i] != kFree || w[i].m == 0.0) continue;
      const double d = distance(g.node(i), st_.start, g.dims);
      if (d <= start_radius() + 1.5 * g.spacing && w[i].log() > best) {
        best = w[i].log();
        exit_ = g.node(i);
      }
    }
  }
  void configure(HarmonicField& field) const override { field.set_start_region(st_.start, start_radius(), exit_); }

 private:
  mutable Vec3 exit_{};
};

}  // namespace

ShapeList Problem::avoided() const {
  ShapeList out = st_.obstacles;
  out.insert(out.end(), st_.forbidden.begin(), st_.forbidden.end());
  return out;
}

std::unique_ptr<Problem> make_problem(const PlannerSettings& st) {
  const bool weighted = !st.fitness.empty();
  if (st.drift && (weighted || !st.regions.empty()))
    throw SettingError("drift_gain", "the drift planner takes neither directional regions nor a fitness map");
  if (st.drift) return std::make_unique<DriftProblem>(st);
  if (weighted && !st.regions.empty())
    throw SettingError("regions", "directional regions and a fitness map cannot be combined");
  if (weighted) return std::make_unique<WeightedProblem>(st);
  if (!st.regions.empty()) return std::make_unique<DirectionalProblem>(st);
  return std::make_unique<HarmonicProblem>(st);
}

}  // namespace hpfvva
