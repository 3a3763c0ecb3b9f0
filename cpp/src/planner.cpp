#include "hpfvva/planner.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace hpfvva {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double distance(const Vec3& a, const Vec3& b, int dims) {
  double s = 0.0;
  for (int k = 0; k < dims; ++k) s += (a[k] - b[k]) * (a[k] - b[k]);
  return std::sqrt(s);
}

// Nodes of the grid cell holding p.
std::vector<std::int64_t> cell_corners(const Grid& g, const Vec3& p) {
  std::int64_t i0[3] = {0, 0, 0};
  for (int k = 0; k < g.dims; ++k) {
    const auto i = static_cast<std::int64_t>(std::floor((p[k] - g.lower[k]) / g.spacing));
    i0[k] = std::clamp<std::int64_t>(i, 0, g.shape[k] - 2);
  }
  std::vector<std::int64_t> out;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < (g.dims == 3 ? 2 : 1); ++c) out.push_back(g.index(i0[0] + a, i0[1] + b, i0[2] + c));
  return out;
}

const char* ordering_name(int o) {
  switch (o) {
    case CHOLMOD_NATURAL:
      return "natural";
    case CHOLMOD_AMD:
      return "amd";
    case CHOLMOD_METIS:
      return "metis";
    case CHOLMOD_NESDIS:
      return "nesdis";
    case CHOLMOD_COLAMD:
      return "colamd";
    case CHOLMOD_GIVEN:
      return "grid nested dissection";
    default:
      return "other";
  }
}
// Deep mazes: the factorization's couplings across long corridors underflow double precision, which
// leaves W = 0 (or values resting on denormal factor entries) far down the maze. Nodes with
// W < 1e-200 * scale are solved again, as their own Dirichlet problem with the resolved values around
// them as boundary data rescaled to O(1), until every connected free node is resolved. W on a region is
// fixed by its boundary values alone, so the peeled solves are the same discrete solution.
void resolve_deep_regions(const Grid& g, const std::vector<std::uint8_t>& kind, bool open, std::vector<XFloat>& w,
                          PlanResult& res, const std::vector<double>& conductivity) {
  const std::int64_t n = g.size();
  const double log_floor = std::log(1e-200), ln2 = std::log(2.0);
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  // Level 0 (the global solve) resolves W >= 1e-200 (the goal holds W = 1).
  std::vector<std::uint8_t> deep(n, 0);
  std::int64_t count = 0;
  for (std::int64_t i = 0; i < n; ++i)
    if (kind[i] == kFree && (w[i].m == 0.0 || w[i].log() < log_floor)) {
      deep[i] = 1;
      ++count;
    }
  for (int level = 1; count > 0 && level < 256; ++level) {
    // Boundary data: resolved nodes next to the deep region, rescaled by the largest exponent among them.
    std::vector<double> values(n, 0.0);
    std::int64_t emax = std::numeric_limits<std::int64_t>::min();
    std::vector<std::int64_t> ring;
    for (std::int64_t i = 0; i < n; ++i) {
      if (deep[i] || w[i].m == 0.0) continue;
      const Index3 a = g.unravel(i);
      bool touches = false;
      for (int k = 0; k < g.dims && !touches; ++k)
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          const std::int64_t c = a[k] + sgn;
          if (c >= 0 && c < g.shape[k] && deep[i + sgn * stride[k]]) touches = true;
        }
      if (touches) {
        ring.push_back(i);
        emax = std::max(emax, w[i].e);
      }
    }
    if (ring.empty()) return;
    for (auto i : ring) values[i] = w[i].relative(emax);
    std::vector<std::uint8_t> dirichlet(n);
    for (std::int64_t i = 0; i < n; ++i) dirichlet[i] = !deep[i];
    HarmonicSolver sub(LaplacianSystem::assemble(g, dirichlet, open, conductivity));
    const std::vector<XFloat> x = sub.solve_extended(values);
    res.levels = level + 1;
    res.deep_unknowns += count;
    const double level_floor = log_floor + static_cast<double>(emax * XFloat::kShift) * ln2;
    std::int64_t left = 0;
    for (std::int64_t i = 0; i < n; ++i) {
      if (!deep[i]) continue;
      XFloat v = x[i];
      if (v.m != 0.0) v.e += emax;
      w[i] = v;
      if (v.m != 0.0 && v.log() >= level_floor) {
        deep[i] = 0;
      } else {
        ++left;
      }
    }
    if (left == count) return;  // no progress: flat_cells reports what is left
    count = left;
  }
}
// Forward (1) where -grad V . Lambda = grad W . Lambda > 0 at the node, by central differences of W
// (one-sided at the grid's edge), in the node's own scale.
std::vector<std::uint8_t> forward_flags(const Grid& g, const std::vector<XFloat>& w,
                                        const std::vector<std::int64_t>& nodes, const std::vector<Vec3>& dirs) {
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  std::vector<std::uint8_t> out(nodes.size());
  for (std::size_t q = 0; q < nodes.size(); ++q) {
    const std::int64_t i = nodes[q];
    const Index3 a = g.unravel(i);
    std::int64_t emax = w[i].e;
    std::int64_t lo[3], hi[3];
    for (int k = 0; k < g.dims; ++k) {
      lo[k] = a[k] > 0 ? i - stride[k] : i;
      hi[k] = a[k] + 1 < g.shape[k] ? i + stride[k] : i;
      emax = std::max({emax, w[lo[k]].e, w[hi[k]].e});
    }
    double dot = 0.0;
    for (int k = 0; k < g.dims; ++k) dot += (w[hi[k]].relative(emax) - w[lo[k]].relative(emax)) * dirs[q][k];
    out[q] = dot > 0.0;
  }
  return out;
}

// Eq. (3) is nonlinear: sigma depends on the solution. Fixed-point iteration on the forward/backward
// pattern; each step only refactors (the sparsity pattern is fixed because sigma > 0). Stops when the pattern
// repeats itself (settled), when it returns to an earlier pattern (a cycle), or after the iteration limit.
void directional_iteration(const PlannerSettings& st, const Grid& g, const std::vector<std::uint8_t>& kind,
                           const std::vector<std::int64_t>& nodes, const std::vector<Vec3>& dirs,
                           const std::vector<double>& values, std::vector<double>& cond, HarmonicSolver& solver,
                           std::vector<XFloat>& w, PlanResult& res) {
  std::vector<std::vector<std::uint8_t>> history;
  std::vector<std::uint8_t> current(nodes.size(), 1);
  res.directional_status = "not_settled";
  for (int it = 1; it <= st.max_directional_iterations; ++it) {
    const std::vector<std::uint8_t> flags = forward_flags(g, w, nodes, dirs);
    std::int64_t changed = 0;
    for (std::size_t q = 0; q < flags.size(); ++q) changed += flags[q] != current[q];
    res.directional_iterations = it;
    if (changed == 0) {
      res.directional_status = "settled";
      break;
    }
    history.push_back(current);
    for (std::size_t h = 0; h < history.size(); ++h)
      if (history[h] == flags) {
        res.directional_status = "cycle";
        res.directional_period = static_cast<int>(history.size() - h);
      }
    res.directional_changed = changed;
    if (res.directional_status == "cycle") break;
    current = flags;
    for (std::size_t q = 0; q < nodes.size(); ++q) cond[nodes[q]] = flags[q] ? st.sigma_forward : st.sigma_backward;
    solver.refactor(cond);
    std::vector<XFloat> next = solver.solve_extended(values);
    resolve_deep_regions(g, kind, solver.system().open_boundary, next, res, cond);
    double change = 0.0;
    for (std::size_t i = 0; i < w.size(); ++i)
      if (w[i].m != 0.0 && next[i].m != 0.0)
        change = std::max(change, std::abs(std::expm1(next[i].log() - w[i].log())));
    res.directional_change = change;
    w = std::move(next);
  }
  res.directional_backward = 0;
  for (auto f : current) res.directional_backward += f == 0;
}
}  // namespace

double default_margin(const Grid& grid) { return 0.5 * grid.spacing * std::sqrt(static_cast<double>(grid.dims)); }

PlanResult plan(const PlannerSettings& st) {
  const Grid& g = st.grid;
  PlanResult res;
  if (st.formulation != "scaled" && st.formulation != "direct")
    throw std::invalid_argument("formulation must be \"scaled\" or \"direct\"");
  res.margin = st.margin < 0.0 ? default_margin(g) : st.margin;
  res.goal_radius = st.goal_radius > 0.0 ? st.goal_radius : 2.0 * g.spacing;
  if (!g.contains(st.goal)) throw std::invalid_argument("goal lies outside the world");
  if (!g.contains(st.start)) throw std::invalid_argument("start lies outside the world");
  if (!st.obstacles.empty() && signed_distance(st.obstacles, st.goal) <= 0.0)
    throw std::invalid_argument("goal lies inside an obstacle");
  if (!st.obstacles.empty() && signed_distance(st.obstacles, st.start) <= 0.0)
    throw std::invalid_argument("start lies inside an obstacle");

  const auto t_assemble = Clock::now();
  std::vector<std::uint8_t> kind = mark_nodes(g, st.obstacles, res.margin);
  const std::int64_t n = g.size();
  const bool weighted = !st.fitness.empty();
  if (weighted && static_cast<std::int64_t>(st.fitness.size()) != n)
    throw std::invalid_argument("fitness must have one value per grid node");
  if (!st.open_boundary && !weighted)
    for (std::int64_t i = 0; i < n; ++i)
      if (g.on_boundary(i)) kind[i] = kObstacle;
  const bool open = st.open_boundary || weighted;  // eq. (4): zero flux on the outer boundary
  const double start_radius = st.start_radius > 0.0 ? st.start_radius : 2.0 * g.spacing;
  if (weighted) {
    for (std::int64_t i = 0; i < n; ++i) {
      if (!(st.fitness[i] >= 0.0 && st.fitness[i] <= 1.0)) throw std::invalid_argument("fitness must lie in [0, 1]");
      if (kind[i] == kFree && st.fitness[i] == 0.0) kind[i] = kExcluded;
    }
    std::int64_t start_nodes = 0;
    for (std::int64_t i = 0; i < n; ++i)
      if (kind[i] == kFree && distance(g.node(i), st.start, g.dims) <= start_radius) {
        kind[i] = kStart;
        ++start_nodes;
      }
    if (start_nodes == 0)
      throw std::invalid_argument("the start region (radius " + std::to_string(start_radius) +
                                  ") holds no free grid node; increase start_radius or refine the resolution");
  }
  res.cells = n;
  for (std::int64_t i = 0; i < n; ++i) res.free_cells += (kind[i] == kFree);

  // Goal region: free nodes within goal_radius of the goal.
  std::deque<std::int64_t> queue;
  for (std::int64_t i = 0; i < n; ++i)
    if (kind[i] == kFree && distance(g.node(i), st.goal, g.dims) <= res.goal_radius) {
      kind[i] = kGoal;
      queue.push_back(i);
    }
  res.goal_cells = static_cast<std::int64_t>(queue.size());
  if (queue.empty()) {
    std::ostringstream msg;
    msg << "the goal region (radius " << res.goal_radius
        << ") holds no free grid node; increase goal_radius or refine the resolution";
    throw std::invalid_argument(msg.str());
  }
  // Free nodes connected to the goal (breadth-first over the stencil's neighbours); the others are cut off.
  std::vector<std::uint8_t> seen(n, 0);
  for (auto i : queue) seen[i] = 1;
  const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
  while (!queue.empty()) {
    const std::int64_t i = queue.front();
    queue.pop_front();
    const Index3 a = g.unravel(i);
    for (int k = 0; k < g.dims; ++k)
      for (int sgn = -1; sgn <= 1; sgn += 2) {
        const std::int64_t c = a[k] + sgn;
        if (c < 0 || c >= g.shape[k]) continue;
        const std::int64_t j = i + sgn * stride[k];
        if (!seen[j] && kind[j] == kFree) {
          seen[j] = 1;
          queue.push_back(j);
        }
      }
  }
  for (std::int64_t i = 0; i < n; ++i) {
    if (kind[i] == kFree && !seen[i]) kind[i] = kUnreached;
    res.reachable_cells += (kind[i] == kFree || kind[i] == kGoal);
  }

  bool any_open_corner = false;
  for (auto c : cell_corners(g, st.start)) {
    if (kind[c] == kFree || kind[c] == kGoal) res.start_connected = true;
    if (kind[c] != kObstacle) any_open_corner = true;
  }
  Vec3 exit = st.start;
  if (weighted) {  // connected when a start-region node touches a reachable node
    res.start_connected = false;
    const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
    for (std::int64_t i = 0; i < n && !res.start_connected; ++i) {
      if (kind[i] != kStart) continue;
      const Index3 a = g.unravel(i);
      for (int k = 0; k < g.dims; ++k)
        for (int sgn = -1; sgn <= 1; sgn += 2) {
          const std::int64_t c = a[k] + sgn;
          if (c >= 0 && c < g.shape[k] && (kind[i + sgn * stride[k]] == kFree || kind[i + sgn * stride[k]] == kGoal))
            res.start_connected = true;
        }
    }
  }
  if (!any_open_corner) {
    std::ostringstream msg;
    msg << "start lies within the obstacle margin (" << res.margin
        << ") at this resolution: every node of its grid cell is an obstacle node; refine the resolution or move the "
           "start";
    throw std::invalid_argument(msg.str());
  }

  // Directional regions (eq. 3): their nodes start at sigma_forward.
  std::vector<double> cond;
  std::vector<std::int64_t> region_nodes;
  std::vector<Vec3> region_dirs;
  if (weighted) {
    cond = st.fitness;  // beta as the conductivity of eq. (4); beta = 0 nodes carry no edge
    for (std::int64_t i = 0; i < n; ++i)
      if (kind[i] == kExcluded) cond[i] = 0.0;
  }
  if (!st.regions.empty()) {
    if (weighted) throw std::invalid_argument("directional regions and a fitness map cannot be combined");
    if (!(st.sigma_forward > 0.0) || !(st.sigma_backward > 0.0))
      throw std::invalid_argument("sigma_forward and sigma_backward must be positive");
    cond.assign(n, 1.0);
    for (std::int64_t i = 0; i < n; ++i) {
      if (kind[i] != kFree && kind[i] != kGoal) continue;
      const Vec3 p = g.node(i);
      for (const auto& r : st.regions)
        if (r.shape->signed_distance(p) <= 0.0) {
          region_nodes.push_back(i);
          region_dirs.push_back(r.direction);
          cond[i] = st.sigma_forward;
          break;
        }
    }
    res.directional_nodes = static_cast<std::int64_t>(region_nodes.size());
  }

  std::vector<std::uint8_t> dirichlet(n);
  for (std::int64_t i = 0; i < n; ++i) dirichlet[i] = kind[i] != kFree;
  LaplacianSystem system = LaplacianSystem::assemble(g, dirichlet, open, cond);
  res.unknowns = system.matrix.n;
  res.assemble_seconds = seconds_since(t_assemble);

  std::vector<XFloat> w(n);
  if (res.unknowns == 0) {
    for (std::int64_t i = 0; i < n; ++i) w[i] = XFloat::from_double(kind[i] == kGoal ? 1.0 : 0.0);
  } else {
    const auto t_factor = Clock::now();
    HarmonicSolver solver(std::move(system));
    res.factor_seconds = seconds_since(t_factor);
    res.factor_nonzeros = solver.factor().factor_nonzeros();
    res.ordering = ordering_name(solver.factor().ordering());
    const auto t_solve = Clock::now();
    if (st.formulation == "scaled") {
      // W = 1 - V: W = 1 on the goal, 0 on obstacles and the outer boundary (eq. (1) rewritten).
      std::vector<double> values(n);
      for (std::int64_t i = 0; i < n; ++i) values[i] = kind[i] == kGoal ? 1.0 : 0.0;
      w = solver.solve_extended(values);
      res.levels = 1;
      resolve_deep_regions(g, kind, open, w, res, cond);
      if (!region_nodes.empty())
        directional_iteration(st, g, kind, region_nodes, region_dirs, values, cond, solver, w, res);
    } else {
      // Eq. (1) as printed: V = 1 on obstacles, 0 on the goal, in double precision.
      std::vector<double> values(n);
      for (std::int64_t i = 0; i < n; ++i) values[i] = kind[i] == kGoal ? 0.0 : 1.0;
      const std::vector<double> v = solver.solve(values);
      for (std::int64_t i = 0; i < n; ++i)
        w[i] = XFloat::from_double(kind[i] == kFree || kind[i] == kGoal ? 1.0 - v[i] : 0.0);
    }
    res.triangular_seconds = seconds_since(t_solve);
  }
  res.solve_seconds = res.assemble_seconds + res.factor_seconds + res.triangular_seconds;

  if (weighted) {
    // Excluded (beta = 0) nodes take their free neighbours' mean, two layers deep, so that the interpolated
    // gradient next to them is one-sided (zero normal flux) instead of crossing into them.
    const std::int64_t stride[3] = {g.shape[1] * g.shape[2], g.shape[2], 1};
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
    // Exit of the start region: its rim node of largest W (steepest ascent from the start).
    double best = -std::numeric_limits<double>::infinity();
    for (std::int64_t i = 0; i < n; ++i) {
      if (kind[i] != kFree || w[i].m == 0.0) continue;
      const double d = distance(g.node(i), st.start, g.dims);
      if (d <= start_radius + 1.5 * g.spacing && w[i].log() > best) {
        best = w[i].log();
        exit = g.node(i);
      }
    }
  }
  auto field = std::make_shared<HarmonicField>(g, std::move(w), std::move(kind), open);
  if (weighted) field->set_start_region(st.start, start_radius, exit);
  res.flat_cells = field->count_flat(st.flat_tolerance, st.formulation == "scaled");
  res.field = field;

  if (!res.start_connected) {
    res.status = "not_reached";
    res.message = "the start is not connected to the goal: no free route exists at this resolution";
    res.path.points.push_back(st.start);
    res.path.s.push_back(0.0);
    res.path.status = "unreachable";
    res.path.min_clearance =
        st.obstacles.empty() ? std::numeric_limits<double>::infinity() : signed_distance(st.obstacles, st.start);
    res.path.min_boundary_clearance = std::numeric_limits<double>::infinity();
    return res;
  }
  if (st.compute_path) {
    const auto t_path = Clock::now();
    ShapeList avoid = st.obstacles;
    avoid.insert(avoid.end(), st.forbidden.begin(), st.forbidden.end());
    res.path = integrate_path(*field, avoid, st.start, st.goal, res.goal_radius, st.path);
    res.path_seconds = seconds_since(t_path);
    res.status = res.path.status == "reached" ? "reached" : "not_reached";
    res.message = res.path.message;
  }
  return res;
}

}  // namespace hpfvva

namespace hpfvva {

Replanner::Replanner(const PlannerSettings& st) : st_(st) {
  PlannerSettings probe = st;
  probe.compute_path = false;
  const PlanResult base = plan(probe);  // validates the world and marks the static nodes
  kind_ = base.field->kind();
  margin_ = base.margin;
  const Grid& g = st.grid;
  std::vector<std::uint8_t> dirichlet(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) dirichlet[i] = kind_[i] != kFree;
  solver_ = std::make_unique<HarmonicSolver>(LaplacianSystem::assemble(g, dirichlet, st.open_boundary));
  std::vector<double> values(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) values[i] = kind_[i] == kGoal ? 1.0 : 0.0;
  base_rhs_ = solver_->system().rhs(values);
}

std::shared_ptr<const HarmonicField> Replanner::replan(const std::vector<Vec3>& centers,
                                                       const std::vector<double>& radii) {
  const auto t0 = Clock::now();
  const Grid& g = st_.grid;
  const LaplacianSystem& sys = solver_->system();
  std::vector<std::uint8_t> moving(sys.matrix.n, 0);
  std::vector<std::uint8_t> kind = kind_;
  for (std::size_t c = 0; c < centers.size(); ++c) {
    ShapeList one{std::make_shared<SphereShape>(g.dims, centers[c], std::max(radii[c], 1e-12))};
    const auto mask = mark_nodes(g, one, margin_);
    for (std::int64_t i = 0; i < g.size(); ++i)
      if (mask[i] && sys.unknown_of_node[i] >= 0) {
        moving[sys.unknown_of_node[i]] = 1;
        kind[i] = kObstacle;
      }
  }
  std::vector<double> values = sys.matrix.values;
  for (std::int64_t j = 0; j < sys.matrix.n; ++j)
    for (std::int64_t k = sys.matrix.colptr[j]; k < sys.matrix.colptr[j + 1]; ++k) {
      const std::int64_t i = sys.matrix.rowind[k];
      if (i == j) {
        if (moving[j]) values[k] = 1.0;
      } else if (moving[i] || moving[j]) {
        values[k] = 0.0;
      }
    }
  solver_->factor().refactor(values);
  std::vector<double> b = base_rhs_;
  for (std::int64_t u = 0; u < sys.matrix.n; ++u)
    if (moving[u]) b[u] = 0.0;
  const std::vector<XFloat> x = solver_->factor().solve_extended(b);
  std::vector<XFloat> w(g.size());
  for (std::int64_t i = 0; i < g.size(); ++i) w[i] = XFloat::from_double(kind_[i] == kGoal ? 1.0 : 0.0);
  for (std::int64_t u = 0; u < sys.matrix.n; ++u)
    if (!moving[u]) w[sys.node_of_unknown[u]] = x[u];
  auto field = std::make_shared<HarmonicField>(g, std::move(w), std::move(kind), st_.open_boundary);
  last_flat_ = field->count_flat(st_.flat_tolerance, true);
  ++replans_;
  seconds_ += seconds_since(t0);
  return field;
}

}  // namespace hpfvva
