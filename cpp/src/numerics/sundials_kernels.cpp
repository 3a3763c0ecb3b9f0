// Optimized kernels for SUNDIALS' serial vectors and dense matrices, and a dense LU linear solver.
//
// Debian 12's SUNDIALS 6.4.1 is built without compiler optimization (its objects are -O0 code: every
// local lives on the stack), and for the 9- to 12-dimensional VVA system CVODE spends most of its time in
// these small kernels. The integrator logic stays Debian's; the kernels are replaced through the ops
// tables that SUNDIALS' object model exposes (clones copy the table), and the linear solver is a
// SUNLinearSolver of our own on Eigen's partial-pivoting LU. Semantics follow the SUNDIALS manual,
// including its aliasing rules (z may be x or y; in the fused operations Z[j] may be Y[j] or X[0]).
#include <sundials/sundials_linearsolver.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <Eigen/Dense>
#include <cmath>
#include <new>
#include <stdexcept>

#include "hpfvva/numerics/sundials.hpp"

namespace hpfvva {
namespace {

using Array = Eigen::Map<Eigen::ArrayXd>;

inline Array arr(N_Vector v) { return {NV_DATA_S(v), NV_LENGTH_S(v)}; }

void linear_sum(double a, N_Vector x, double b, N_Vector y, N_Vector z) { arr(z) = a * arr(x) + b * arr(y); }
void constant(double c, N_Vector z) { arr(z).setConstant(c); }
void prod(N_Vector x, N_Vector y, N_Vector z) { arr(z) = arr(x) * arr(y); }
void div(N_Vector x, N_Vector y, N_Vector z) { arr(z) = arr(x) / arr(y); }
void scale(double c, N_Vector x, N_Vector z) { arr(z) = c * arr(x); }
void abs_(N_Vector x, N_Vector z) { arr(z) = arr(x).abs(); }
void inv(N_Vector x, N_Vector z) { arr(z) = arr(x).inverse(); }
void add_const(N_Vector x, double b, N_Vector z) { arr(z) = arr(x) + b; }
double dot(N_Vector x, N_Vector y) { return (arr(x) * arr(y)).sum(); }
double max_norm(N_Vector x) { return NV_LENGTH_S(x) > 0 ? arr(x).abs().maxCoeff() : 0.0; }
double wsqrsum(N_Vector x, N_Vector w) { return (arr(x) * arr(w)).square().sum(); }
double wrms_norm(N_Vector x, N_Vector w) { return std::sqrt(wsqrsum(x, w) / static_cast<double>(NV_LENGTH_S(x))); }
double min_(N_Vector x) { return arr(x).minCoeff(); }

// z = sum_j c_j X_j (z may be X_0).
int linear_combination(int nvec, double* c, N_Vector* X, N_Vector z) {
  const sunindextype n = NV_LENGTH_S(z);
  double* zd = NV_DATA_S(z);
  for (sunindextype i = 0; i < n; ++i) {
    double s = 0.0;
    for (int j = 0; j < nvec; ++j) s += c[j] * NV_DATA_S(X[j])[i];
    zd[i] = s;
  }
  return 0;
}
// Z_j = a_j x + Y_j.
int scale_add_multi(int nvec, double* a, N_Vector x, N_Vector* Y, N_Vector* Z) {
  for (int j = 0; j < nvec; ++j) arr(Z[j]) = a[j] * arr(x) + arr(Y[j]);
  return 0;
}
int dot_multi(int nvec, N_Vector x, N_Vector* Y, double* d) {
  for (int j = 0; j < nvec; ++j) d[j] = dot(x, Y[j]);
  return 0;
}
int linear_sum_array(int nvec, double a, N_Vector* X, double b, N_Vector* Y, N_Vector* Z) {
  for (int j = 0; j < nvec; ++j) linear_sum(a, X[j], b, Y[j], Z[j]);
  return 0;
}
int scale_array(int nvec, double* c, N_Vector* X, N_Vector* Z) {
  for (int j = 0; j < nvec; ++j) scale(c[j], X[j], Z[j]);
  return 0;
}
int const_array(int nvec, double c, N_Vector* Z) {
  for (int j = 0; j < nvec; ++j) constant(c, Z[j]);
  return 0;
}
int wrms_norm_array(int nvec, N_Vector* X, N_Vector* W, double* norms) {
  for (int j = 0; j < nvec; ++j) norms[j] = wrms_norm(X[j], W[j]);
  return 0;
}

// Dense matrices: column-major M x N in one block.
using MatrixMap = Eigen::Map<Eigen::MatrixXd>;
inline MatrixMap mat(SUNMatrix a) { return {SM_DATA_D(a), SM_ROWS_D(a), SM_COLUMNS_D(a)}; }

int mat_zero(SUNMatrix a) {
  mat(a).setZero();
  return 0;
}
int mat_copy(SUNMatrix a, SUNMatrix b) {
  if (SM_ROWS_D(a) != SM_ROWS_D(b) || SM_COLUMNS_D(a) != SM_COLUMNS_D(b)) return SUNMAT_ILL_INPUT;
  mat(b) = mat(a);
  return 0;
}
int mat_scale_add_identity(double c, SUNMatrix a) {  // A = c A + I
  auto m = mat(a);
  m *= c;
  m.diagonal().array() += 1.0;
  return 0;
}
int mat_scale_add(double c, SUNMatrix a, SUNMatrix b) {  // A = c A + B
  if (SM_ROWS_D(a) != SM_ROWS_D(b) || SM_COLUMNS_D(a) != SM_COLUMNS_D(b)) return SUNMAT_ILL_INPUT;
  auto m = mat(a);
  m = c * m + mat(b);
  return 0;
}
SUNMatrix mat_clone(SUNMatrix a) {
  SUNMatrix b = SUNDenseMatrix(SM_ROWS_D(a), SM_COLUMNS_D(a), a->sunctx);
  if (b) use_compiled_kernels(b);
  return b;
}

// The linear solver: LU with partial pivoting of the iteration matrix I - gamma J.
struct LuContent {
  Eigen::PartialPivLU<Eigen::MatrixXd> lu;
  sunindextype last_flag = 0;
};
inline LuContent& content(SUNLinearSolver s) { return *static_cast<LuContent*>(s->content); }

SUNLinearSolver_Type lu_type(SUNLinearSolver) { return SUNLINEARSOLVER_DIRECT; }
SUNLinearSolver_ID lu_id(SUNLinearSolver) { return SUNLINEARSOLVER_CUSTOM; }
int lu_initialize(SUNLinearSolver s) {
  content(s).last_flag = 0;
  return SUNLS_SUCCESS;
}
int lu_setup(SUNLinearSolver s, SUNMatrix a) {
  auto& c = content(s);
  if (SM_ROWS_D(a) != SM_COLUMNS_D(a)) return c.last_flag = SUNLS_ILL_INPUT;
  c.lu.compute(mat(a));
  // A zero pivot (exactly singular): recoverable, as the dense solver reports it (CVODE retries).
  const auto d = c.lu.matrixLU().diagonal();
  for (Eigen::Index k = 0; k < d.size(); ++k)
    if (d[k] == 0.0 || !std::isfinite(d[k])) {
      c.last_flag = k + 1;
      return SUNLS_LUFACT_FAIL;
    }
  c.last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}
int lu_solve(SUNLinearSolver s, SUNMatrix, N_Vector x, N_Vector b, double) {
  auto& c = content(s);
  arr(x) = c.lu.solve(arr(b).matrix()).array();
  c.last_flag = SUNLS_SUCCESS;
  return SUNLS_SUCCESS;
}
sunindextype lu_last_flag(SUNLinearSolver s) { return content(s).last_flag; }
int lu_free(SUNLinearSolver s) {
  if (!s) return SUNLS_SUCCESS;
  delete static_cast<LuContent*>(s->content);
  s->content = nullptr;
  SUNLinSolFreeEmpty(s);
  return SUNLS_SUCCESS;
}

}  // namespace

void use_compiled_kernels(N_Vector v) {
  if (N_VGetVectorID(v) != SUNDIALS_NVEC_SERIAL)
    throw std::invalid_argument("use_compiled_kernels: not a serial vector");
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = linear_sum;
  o->nvconst = constant;
  o->nvprod = prod;
  o->nvdiv = div;
  o->nvscale = scale;
  o->nvabs = abs_;
  o->nvinv = inv;
  o->nvaddconst = add_const;
  o->nvdotprod = dot;
  o->nvdotprodlocal = dot;
  o->nvmaxnorm = max_norm;
  o->nvmaxnormlocal = max_norm;
  o->nvwrmsnorm = wrms_norm;
  o->nvwsqrsumlocal = wsqrsum;
  o->nvmin = min_;
  o->nvminlocal = min_;
  o->nvlinearcombination = linear_combination;
  o->nvscaleaddmulti = scale_add_multi;
  o->nvdotprodmulti = dot_multi;
  o->nvlinearsumvectorarray = linear_sum_array;
  o->nvscalevectorarray = scale_array;
  o->nvconstvectorarray = const_array;
  o->nvwrmsnormvectorarray = wrms_norm_array;
}

void use_compiled_kernels(SUNMatrix a) {
  if (SUNMatGetID(a) != SUNMATRIX_DENSE) throw std::invalid_argument("use_compiled_kernels: not a dense matrix");
  a->ops->zero = mat_zero;
  a->ops->copy = mat_copy;
  a->ops->scaleaddi = mat_scale_add_identity;
  a->ops->scaleadd = mat_scale_add;
  a->ops->clone = mat_clone;
}

DenseMatrix::DenseMatrix(sunindextype n, SUNContext ctx, bool compiled_kernels) : m_(SUNDenseMatrix(n, n, ctx)) {
  if (!m_) throw std::runtime_error("SUNDenseMatrix failed");
  if (compiled_kernels) use_compiled_kernels(m_);
}

SUNLinearSolver dense_lu_solver(SUNContext ctx) {
  SUNLinearSolver s = SUNLinSolNewEmpty(ctx);
  if (!s) throw std::runtime_error("SUNLinSolNewEmpty failed");
  s->content = new (std::nothrow) LuContent();
  if (!s->content) {
    SUNLinSolFreeEmpty(s);
    throw std::runtime_error("dense_lu_solver: out of memory");
  }
  s->ops->gettype = lu_type;
  s->ops->getid = lu_id;
  s->ops->initialize = lu_initialize;
  s->ops->setup = lu_setup;
  s->ops->solve = lu_solve;
  s->ops->lastflag = lu_last_flag;
  s->ops->free = lu_free;
  return s;
}

}  // namespace hpfvva
