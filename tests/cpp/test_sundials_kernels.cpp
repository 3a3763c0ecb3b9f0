// The compiled vector, matrix and linear-solver kernels against SUNDIALS' own serial and dense
// implementations (the reference here), including the aliasing the SUNDIALS manual allows.
#include <gtest/gtest.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <cmath>
#include <random>
#include <vector>

#include "hpfvva/numerics/sundials.hpp"

using namespace hpfvva;

namespace {
// Two families of vectors with the same contents: SUNDIALS' serial kernels and the compiled ones.
struct Pair {
  Pair(sunindextype n, SUNContext ctx, std::mt19937& rng, bool positive = false) : ref(n, ctx), fast(n, ctx) {
    N_VEnableFusedOps_Serial(ref, SUNTRUE);
    N_VEnableFusedOps_Serial(fast, SUNTRUE);
    use_compiled_kernels(fast);
    std::uniform_real_distribution<double> d(positive ? 0.5 : -2.0, 2.0);
    for (sunindextype i = 0; i < n; ++i) ref.data()[i] = fast.data()[i] = d(rng);
  }
  double diff() const {
    double e = 0.0;
    for (sunindextype i = 0; i < N_VGetLength(ref); ++i) e = std::max(e, std::abs(ref.data()[i] - fast.data()[i]));
    return e;
  }
  SerialVector ref, fast;
};
constexpr double kTol = 1e-14;
}  // namespace

TEST(SundialsKernels, VectorOperationsMatchTheSerialImplementation) {
  SunContext sun;
  std::mt19937 rng(7);
  for (sunindextype n : {1, 9, 37}) {
    Pair x(n, sun, rng), y(n, sun, rng), z(n, sun, rng), w(n, sun, rng, true);
    auto both = [&](auto op) {
      op(x.ref, y.ref, z.ref, w.ref);
      op(x.fast, y.fast, z.fast, w.fast);
      EXPECT_LT(z.diff(), kTol);
      EXPECT_LT(x.diff(), kTol);
    };
    both([](N_Vector a, N_Vector b, N_Vector c, N_Vector) { N_VLinearSum(0.3, a, -1.7, b, c); });
    both([](N_Vector a, N_Vector b, N_Vector, N_Vector) { N_VLinearSum(1.0, a, 2.5, b, a); });   // z = x
    both([](N_Vector a, N_Vector b, N_Vector, N_Vector) { N_VLinearSum(-1.0, b, 0.5, a, a); });  // z = y
    both([](N_Vector, N_Vector, N_Vector c, N_Vector) { N_VConst(3.25, c); });
    both([](N_Vector a, N_Vector b, N_Vector c, N_Vector) { N_VProd(a, b, c); });
    both([](N_Vector a, N_Vector, N_Vector c, N_Vector d) { N_VDiv(a, d, c); });
    both([](N_Vector a, N_Vector, N_Vector c, N_Vector) { N_VScale(-0.7, a, c); });
    both([](N_Vector a, N_Vector, N_Vector, N_Vector) { N_VScale(1.3, a, a); });
    both([](N_Vector a, N_Vector, N_Vector c, N_Vector) { N_VAbs(a, c); });
    both([](N_Vector, N_Vector, N_Vector c, N_Vector d) { N_VInv(d, c); });
    both([](N_Vector a, N_Vector, N_Vector c, N_Vector) { N_VAddConst(a, -0.25, c); });
    EXPECT_NEAR(N_VDotProd(x.ref, y.ref), N_VDotProd(x.fast, y.fast), kTol * n);
    EXPECT_EQ(N_VMaxNorm(x.ref), N_VMaxNorm(x.fast));
    EXPECT_EQ(N_VMin(x.ref), N_VMin(x.fast));
    EXPECT_NEAR(N_VWrmsNorm(x.ref, w.ref), N_VWrmsNorm(x.fast, w.fast), kTol);
    EXPECT_NEAR(N_VWSqrSumLocal(x.ref, w.ref), N_VWSqrSumLocal(x.fast, w.fast), kTol * n);

    // Fused operations, with z = X[0] and Z[j] = Y[j].
    double c[3] = {0.5, -1.25, 2.0};
    {
      N_Vector xr[3] = {z.ref, x.ref, y.ref}, xf[3] = {z.fast, x.fast, y.fast};
      N_VLinearCombination(3, c, xr, z.ref);
      N_VLinearCombination(3, c, xf, z.fast);
      EXPECT_LT(z.diff(), kTol);
    }
    {
      N_Vector yr[2] = {y.ref, z.ref}, yf[2] = {y.fast, z.fast};
      N_VScaleAddMulti(2, c, x.ref, yr, yr);
      N_VScaleAddMulti(2, c, x.fast, yf, yf);
      EXPECT_LT(y.diff(), kTol);
      EXPECT_LT(z.diff(), kTol);
      double dr[2], df[2];
      N_VDotProdMulti(2, x.ref, yr, dr);
      N_VDotProdMulti(2, x.fast, yf, df);
      EXPECT_NEAR(dr[0], df[0], kTol * n);
      EXPECT_NEAR(dr[1], df[1], kTol * n);
    }
    {
      N_Vector ar[2] = {x.ref, y.ref}, af[2] = {x.fast, y.fast}, br[2] = {z.ref, w.ref}, bf[2] = {z.fast, w.fast};
      N_Vector outr[2] = {z.ref, y.ref}, outf[2] = {z.fast, y.fast};
      N_VLinearSumVectorArray(2, 0.75, ar, -0.5, br, outr);
      N_VLinearSumVectorArray(2, 0.75, af, -0.5, bf, outf);
      EXPECT_LT(z.diff(), kTol);
      EXPECT_LT(y.diff(), kTol);
      N_VScaleVectorArray(2, c, ar, ar);
      N_VScaleVectorArray(2, c, af, af);
      EXPECT_LT(x.diff(), kTol);
      EXPECT_LT(y.diff(), kTol);
      double nr[2], nf[2];
      N_Vector wr[2] = {w.ref, w.ref}, wf[2] = {w.fast, w.fast};
      N_VWrmsNormVectorArray(2, ar, wr, nr);
      N_VWrmsNormVectorArray(2, af, wf, nf);
      EXPECT_NEAR(nr[0], nf[0], kTol);
      EXPECT_NEAR(nr[1], nf[1], kTol);
      N_VConstVectorArray(2, -4.0, ar);
      N_VConstVectorArray(2, -4.0, af);
      EXPECT_LT(x.diff(), kTol);
      EXPECT_LT(y.diff(), kTol);
    }
  }
}

TEST(SundialsKernels, ClonesInheritTheCompiledKernels) {
  SunContext sun;
  SerialVector v(5, sun);
  use_compiled_kernels(v);
  N_Vector c = N_VClone(v);
  EXPECT_EQ(c->ops->nvlinearsum, static_cast<N_Vector>(v)->ops->nvlinearsum);
  N_VDestroy(c);
  DenseMatrix a(4, sun);
  SUNMatrix b = SUNMatClone(a);
  EXPECT_EQ(b->ops->scaleaddi, static_cast<SUNMatrix>(a)->ops->scaleaddi);
  SUNMatDestroy(b);
}

TEST(SundialsKernels, DenseMatrixOperationsAndLuSolveMatchSundials) {
  SunContext sun;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  for (sunindextype n : {1, 9, 20}) {
    DenseMatrix fast(n, sun);
    SUNMatrix ref = SUNDenseMatrix(n, n, sun);
    SUNMatrix b = SUNDenseMatrix(n, n, sun);
    for (sunindextype k = 0; k < n * n; ++k) {
      SUNDenseMatrix_Data(b)[k] = d(rng);
      SUNDenseMatrix_Data(ref)[k] = SUNDenseMatrix_Data(fast)[k] = d(rng);
    }
    auto max_diff = [&] {
      double e = 0.0;
      for (sunindextype k = 0; k < n * n; ++k)
        e = std::max(e, std::abs(SUNDenseMatrix_Data(ref)[k] - SUNDenseMatrix_Data(fast)[k]));
      return e;
    };
    ASSERT_EQ(SUNMatScaleAdd(0.3, ref, b), 0);
    ASSERT_EQ(SUNMatScaleAdd(0.3, fast, b), 0);
    EXPECT_LT(max_diff(), kTol);
    ASSERT_EQ(SUNMatScaleAddI(-0.05, ref), 0);  // I - gamma J, as CVODE forms it
    ASSERT_EQ(SUNMatScaleAddI(-0.05, fast), 0);
    EXPECT_LT(max_diff(), kTol);
    SUNMatrix saved = SUNMatClone(fast);
    ASSERT_EQ(SUNMatCopy(fast, saved), 0);

    // Solve with both solvers; each factors its own copy in place.
    SerialVector rhs(n, sun), xr(n, sun), xf(n, sun);
    for (sunindextype i = 0; i < n; ++i) rhs.data()[i] = d(rng);
    SUNLinearSolver lr = SUNLinSol_Dense(rhs, ref, sun);
    LinearSolver lf(dense_lu_solver(sun), "dense_lu_solver");
    ASSERT_EQ(SUNLinSolSetup(lr, ref), 0);
    ASSERT_EQ(SUNLinSolSetup(lf, fast), 0);
    ASSERT_EQ(SUNLinSolSolve(lr, ref, xr, rhs, 0.0), 0);
    ASSERT_EQ(SUNLinSolSolve(lf, fast, xf, rhs, 0.0), 0);
    // Residual of the fast solution against the saved (unfactored) matrix, and agreement with SUNDIALS.
    SerialVector r(n, sun);
    ASSERT_EQ(SUNMatMatvec(saved, xf, r), 0);
    for (sunindextype i = 0; i < n; ++i) {
      EXPECT_NEAR(r.data()[i], rhs.data()[i], 1e-12);
      EXPECT_NEAR(xf.data()[i], xr.data()[i], 1e-10 * (1.0 + std::abs(xr.data()[i])));
    }
    SUNMatZero(fast);
    for (sunindextype k = 0; k < n * n; ++k) EXPECT_EQ(SUNDenseMatrix_Data(fast)[k], 0.0);
    // An exactly singular matrix is a recoverable failure, as SUNDIALS' dense solver reports it.
    EXPECT_EQ(SUNLinSolSetup(lf, fast), SUNLS_LUFACT_FAIL);
    EXPECT_GT(SUNLinSolLastFlag(lf), 0);
    SUNLinSolFree(lr);
    SUNMatDestroy(saved);
    SUNMatDestroy(ref);
    SUNMatDestroy(b);
  }
}
