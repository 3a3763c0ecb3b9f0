// RAII ownership of SUNDIALS objects; every return code is checked and reported with the function name.
#pragma once
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>

#include <stdexcept>
#include <string>

namespace hpfvva {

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
