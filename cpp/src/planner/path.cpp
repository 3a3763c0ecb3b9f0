#include "hpfvva/planner/path.hpp"

#include <arkode/arkode_erkstep.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "hpfvva/numerics/sundials.hpp"

namespace hpfvva {

const char* to_string(PathStatus s) {
  switch (s) {
    case PathStatus::reached:
      return "reached";
    case PathStatus::stalled:
      return "stalled";
    case PathStatus::collided:
      return "collided";
    case PathStatus::left_world:
      return "left_world";
    case PathStatus::length_limit:
      return "length_limit";
    case PathStatus::failed:
      return "failed";
    case PathStatus::unreachable:
      return "unreachable";
  }
  return "failed";
}

namespace {
struct PathContext {
  const HarmonicField* field;
  const ShapeList* obstacles;
  Vec3 goal;
  double goal_radius;
  int dims;
};

Vec3 to_vec(const double* y, int dims) {
  Vec3 p{0.0, 0.0, 0.0};
  for (int k = 0; k < dims; ++k) p[k] = y[k];
  return p;
}

int path_rhs(double /*t*/, N_Vector y, N_Vector ydot, void* data) {
  const auto* ctx = static_cast<const PathContext*>(data);
  Vec3 dir;
  ctx->field->direction(to_vec(N_VGetArrayPointer(y), ctx->dims), dir);
  double* out = N_VGetArrayPointer(ydot);
  for (int k = 0; k < ctx->dims; ++k) out[k] = dir[k];
  return 0;
}

double boundary_distance(const Grid& g, const Vec3& p) {
  double d = std::numeric_limits<double>::infinity();
  for (int k = 0; k < g.dims; ++k) d = std::min({d, p[k] - g.lower[k], g.upper[k] - p[k]});
  return d;
}

double goal_distance(const Vec3& p, const Vec3& goal, int dims) {
  double s = 0.0;
  for (int k = 0; k < dims; ++k) s += (p[k] - goal[k]) * (p[k] - goal[k]);
  return std::sqrt(s);
}

int path_roots(double /*t*/, N_Vector y, double* g, void* data) {
  const auto* ctx = static_cast<const PathContext*>(data);
  const Vec3 p = to_vec(N_VGetArrayPointer(y), ctx->dims);
  g[0] = goal_distance(p, ctx->goal, ctx->dims) - ctx->goal_radius;
  g[1] = boundary_distance(ctx->field->grid(), p);
  g[2] = ctx->obstacles->empty() ? 1.0 : signed_distance(*ctx->obstacles, p);
  return 0;
}

std::string where(const Vec3& p, int dims) {
  std::ostringstream s;
  s << "(" << p[0] << ", " << p[1];
  if (dims == 3) s << ", " << p[2];
  s << ")";
  return s.str();
}
}  // namespace

KinematicPath integrate_path(const HarmonicField& field, const ShapeList& obstacles, const Vec3& start,
                             const Vec3& goal, double goal_radius, const PathSettings& settings) {
  const Grid& g = field.grid();
  const int dims = g.dims;
  KinematicPath path;
  path.min_clearance = std::numeric_limits<double>::infinity();
  path.min_boundary_clearance = std::numeric_limits<double>::infinity();
  auto record = [&](double s, const Vec3& p) {
    path.s.push_back(s);
    path.points.push_back(p);
    if (!obstacles.empty()) path.min_clearance = std::min(path.min_clearance, signed_distance(obstacles, p));
    path.min_boundary_clearance = std::min(path.min_boundary_clearance, boundary_distance(g, p));
  };
  record(0.0, start);
  if (goal_distance(start, goal, dims) <= goal_radius) {
    path.status = PathStatus::reached;
    return path;
  }

  std::int64_t reachable = 0;
  for (auto k : field.kind()) reachable += (k == kFree || k == kGoal);
  double diag = 0.0;
  for (int k = 0; k < dims; ++k) diag += (g.upper[k] - g.lower[k]) * (g.upper[k] - g.lower[k]);
  const double max_length =
      settings.max_length > 0.0 ? settings.max_length : 2.0 * reachable * g.spacing + 4.0 * std::sqrt(diag);
  const double ds = settings.output_spacing > 0.0 ? settings.output_spacing : 0.5 * g.spacing;
  const double atol = settings.atol > 0.0 ? settings.atol : 1e-6 * g.spacing;

  PathContext ctx{&field, &obstacles, goal, goal_radius, dims};
  SunContext sun;
  SerialVector y(dims, sun);
  use_compiled_kernels(y);
  for (int k = 0; k < dims; ++k) y.data()[k] = start[k];
  IntegratorMemory<ERKStepFree> mem(ERKStepCreate(path_rhs, 0.0, y, sun));
  ErrorCapture errors;
  sundials_check(ERKStepSetErrHandlerFn(mem.get(), ErrorCapture::handler, &errors), "ERKStepSetErrHandlerFn");
  sundials_check(ERKStepSetUserData(mem.get(), &ctx), "ERKStepSetUserData");
  sundials_check(ERKStepSetTableNum(mem.get(), ARKODE_DORMAND_PRINCE_7_4_5), "ERKStepSetTableNum");
  sundials_check(ERKStepSStolerances(mem.get(), settings.rtol, atol), "ERKStepSStolerances");
  sundials_check(ERKStepSetMaxStep(mem.get(), g.spacing), "ERKStepSetMaxStep");
  sundials_check(ERKStepSetMaxNumSteps(mem.get(), 100000), "ERKStepSetMaxNumSteps");
  sundials_check(ERKStepSetStopTime(mem.get(), max_length), "ERKStepSetStopTime");
  sundials_check(ERKStepRootInit(mem.get(), 3, path_roots), "ERKStepRootInit");
  sundials_check(ERKStepSetNoInactiveRootWarn(mem.get()), "ERKStepSetNoInactiveRootWarn");

  Vec3 dir;
  if (!field.direction(start, dir)) {
    path.status = PathStatus::stalled;
    path.message = "the field has no direction at the start " + where(start, dims);
    return path;
  }
  double s = 0.0;
  while (true) {
    const double target = std::min(s + ds, max_length);
    double reached_s = s;
    const int flag = ERKStepEvolve(mem.get(), target, y, &reached_s, ARK_NORMAL);
    if (flag < 0) {
      path.status = PathStatus::failed;
      path.message = "ERKStepEvolve failed with flag " + std::to_string(flag) +
                     (errors.last.empty() ? "" : " (" + errors.last + ")") + " at arc length " +
                     std::to_string(reached_s);
      break;
    }
    s = reached_s;
    const Vec3 p = to_vec(y.data(), dims);
    record(s, p);
    if (flag == ARK_ROOT_RETURN) {
      int info[3] = {0, 0, 0};
      sundials_check(ERKStepGetRootInfo(mem.get(), info), "ERKStepGetRootInfo");
      if (info[0] != 0) {
        path.status = PathStatus::reached;
      } else if (info[2] != 0) {
        path.status = PathStatus::collided;
        path.message = "the path entered an obstacle at " + where(p, dims);
      } else {
        path.status = field.open_boundary() ? PathStatus::left_world : PathStatus::collided;
        path.message = "the path reached the outer boundary at " + where(p, dims);
      }
      break;
    }
    if (s >= max_length * (1.0 - 1e-12)) {
      path.status = PathStatus::length_limit;
      path.message =
          "no arrival within a path length of " + std::to_string(max_length) + "; last point " + where(p, dims);
      break;
    }
    long total_steps = 0;
    ERKStepGetNumSteps(mem.get(), &total_steps);
    if (total_steps > settings.max_steps) {
      path.status = PathStatus::failed;
      path.message = "the path integrator took " + std::to_string(total_steps) +
                     " steps without arriving (the field direction is not resolvable) near " + where(p, dims);
      break;
    }
    if (!field.direction(p, dir)) {
      path.status = PathStatus::stalled;
      path.message = "the field has no direction at " + where(p, dims);
      break;
    }
  }
  path.length = s;
  long nst = 0, nfe = 0;
  ERKStepGetNumSteps(mem.get(), &nst);
  ERKStepGetNumRhsEvals(mem.get(), &nfe);
  path.steps = nst;
  path.rhs_evals = nfe;
  return path;
}

std::vector<double> polyline_distances(const std::vector<Vec3>& points, const std::vector<Vec3>& path, int dims) {
  std::vector<double> out(points.size(), std::numeric_limits<double>::infinity());
  if (path.empty()) return out;
  for (std::size_t q = 0; q < points.size(); ++q) {
    const Vec3& p = points[q];
    double best = std::numeric_limits<double>::infinity();
    if (path.size() == 1) {
      double s2 = 0.0;
      for (int k = 0; k < dims; ++k) s2 += (p[k] - path[0][k]) * (p[k] - path[0][k]);
      best = s2;
    }
    for (std::size_t i = 0; i + 1 < path.size(); ++i) {
      const Vec3 &a = path[i], &b = path[i + 1];
      double ab2 = 0.0, dot = 0.0;
      for (int k = 0; k < dims; ++k) {
        ab2 += (b[k] - a[k]) * (b[k] - a[k]);
        dot += (p[k] - a[k]) * (b[k] - a[k]);
      }
      const double t = std::clamp(dot / std::max(ab2, 1e-300), 0.0, 1.0);
      double d2 = 0.0;
      for (int k = 0; k < dims; ++k) {
        const double e = p[k] - (a[k] + t * (b[k] - a[k]));
        d2 += e * e;
      }
      best = std::min(best, d2);
    }
    out[q] = std::sqrt(best);
  }
  return out;
}

}  // namespace hpfvva
