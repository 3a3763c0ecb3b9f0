// RAII ownership of CHOLMOD's workspace, sparse matrices and the supernodal Cholesky factor.
#pragma once
#include <cholmod.h>

#include <cstdint>
#include <vector>

#include "hpfvva/numerics/xfloat.hpp"

namespace hpfvva {

class CholmodCommon {
 public:
  CholmodCommon();
  ~CholmodCommon();
  CholmodCommon(const CholmodCommon&) = delete;
  CholmodCommon& operator=(const CholmodCommon&) = delete;
  cholmod_common* get() { return &c_; }

 private:
  cholmod_common c_;
};

// A symmetric matrix given by its upper triangle in compressed-column form (0-based, long indices).
struct SymmetricCsc {
  std::int64_t n = 0;
  std::vector<std::int64_t> colptr, rowind;  // rowind[k] <= column for every entry
  std::vector<double> values;
};

// Cholesky factorization A = L L^T (supernodal, fill-reducing ordering) of an SPD matrix. The symbolic
// analysis is done once per sparsity pattern; refactor() with new values on the same pattern only
// repeats the numeric factorization.
class CholmodFactor {
 public:
  // `ordering`: a fill-reducing permutation (ordering[k] = the row eliminated k-th); empty lets CHOLMOD
  // choose (AMD).
  explicit CholmodFactor(const SymmetricCsc& a, const std::vector<std::int64_t>& ordering = {});
  ~CholmodFactor();
  CholmodFactor(const CholmodFactor&) = delete;
  CholmodFactor& operator=(const CholmodFactor&) = delete;

  // New numeric values on the pattern given at construction.
  void refactor(const std::vector<double>& values);
  // x = A^{-1} b by CHOLMOD's own solve (any sign of b).
  std::vector<double> solve(const std::vector<double>& b);
  // x = A^{-1} b in extended-exponent arithmetic over the factor, for b >= 0 and A an M-matrix: every
  // term of both triangular solves then has one sign, so entries keep their relative accuracy at any
  // magnitude (no underflow, no cancellation).
  std::vector<XFloat> solve_extended(const std::vector<double>& b) const;

  std::int64_t n() const { return n_; }
  double factor_nonzeros() const;  // entries of L
  int analyze_count() const { return analyze_count_; }
  double flops() const;
  int ordering() const;  // CHOLMOD_AMD, CHOLMOD_METIS, ...

 private:
  void factorize();
  CholmodCommon common_;
  cholmod_sparse* a_ = nullptr;
  cholmod_factor* l_ = nullptr;
  std::int64_t n_ = 0;
  int analyze_count_ = 0;
};

}  // namespace hpfvva
