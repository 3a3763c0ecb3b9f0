// RAII ownership of SUNDIALS objects; every return code is checked and reported with the function name.
#pragma once
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include <stdexcept>
#include <string>

namespace hpfvva {

// SUNDIALS' error handler: its messages are kept for hpfvva's own one-line report instead of being printed to
// stderr (warnings, error_code > 0, are dropped: the integrator's outcome reports what matters).
struct ErrorCapture {
  std::string last;
  static void handler(int error_code, const char* /*module*/, const char* function, char* msg, void* data) {
    if (error_code < 0 && data != nullptr)
      static_cast<ErrorCapture*>(data)->last = std::string(function ? function : "") + ": " + (msg ? msg : "");
  }
};

inline void sundials_check(int flag, const char* function) {
  if (flag < 0) throw std::runtime_error(std::string(function) + " failed with flag " + std::to_string(flag));
}

class SunContext {
 public:
  SunContext() { sundials_check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create"); }
  ~SunContext() { SUNContext_Free(&ctx_); }
  SunContext(const SunContext&) = delete;
  SunContext& operator=(const SunContext&) = delete;
  operator SUNContext() const { return ctx_; }

 private:
  SUNContext ctx_ = nullptr;
};

class SerialVector {
 public:
  SerialVector(sunindextype n, SUNContext ctx) : v_(N_VNew_Serial(n, ctx)) {
    if (!v_) throw std::runtime_error("N_VNew_Serial failed");
  }
  ~SerialVector() { N_VDestroy(v_); }
  SerialVector(const SerialVector&) = delete;
  SerialVector& operator=(const SerialVector&) = delete;
  operator N_Vector() const { return v_; }
  double* data() const { return N_VGetArrayPointer(v_); }

 private:
  N_Vector v_;
};

// Debian's SUNDIALS objects are compiled without optimization; these replace the kernels of a serial
// vector or a dense matrix (clones inherit them) with compiled Eigen ones (sundials_kernels.cpp).
void use_compiled_kernels(N_Vector v);
void use_compiled_kernels(SUNMatrix dense);
// A SUNLinearSolver (direct) on Eigen's partial-pivoting LU, for dense matrices.
SUNLinearSolver dense_lu_solver(SUNContext ctx);

class DenseMatrix {
 public:
  DenseMatrix(sunindextype n, SUNContext ctx, bool compiled_kernels = true);
  ~DenseMatrix() { SUNMatDestroy(m_); }
  DenseMatrix(const DenseMatrix&) = delete;
  DenseMatrix& operator=(const DenseMatrix&) = delete;
  operator SUNMatrix() const { return m_; }

 private:
  SUNMatrix m_;
};

// Owns a SUNLinearSolver (dense_lu_solver's, or one of SUNDIALS').
class LinearSolver {
 public:
  LinearSolver(SUNLinearSolver s, const char* function) : s_(s) {
    if (!s_) throw std::runtime_error(std::string(function) + " failed");
  }
  ~LinearSolver() { SUNLinSolFree(s_); }
  LinearSolver(const LinearSolver&) = delete;
  LinearSolver& operator=(const LinearSolver&) = delete;
  operator SUNLinearSolver() const { return s_; }

 private:
  SUNLinearSolver s_;
};

// Owns a *Create'd integrator memory block, freed by the matching *Free(void**).
template <void (*Free)(void**)>
class IntegratorMemory {
 public:
  explicit IntegratorMemory(void* mem) : mem_(mem) {
    if (!mem_) throw std::runtime_error("integrator creation failed");
  }
  ~IntegratorMemory() { Free(&mem_); }
  IntegratorMemory(const IntegratorMemory&) = delete;
  IntegratorMemory& operator=(const IntegratorMemory&) = delete;
  void* get() const { return mem_; }

 private:
  void* mem_;
};

}  // namespace hpfvva
