// Extended-exponent reals for the sign-definite triangular solves: value = m * 2^(kShift * e).
// The mantissa is kept with 1 <= |m| < 2^kShift (or m == 0), so two values whose exponents differ by
// two or more differ by a factor above 2^kShift and the smaller one is below rounding of the larger.
#pragma once
#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hpfvva {

struct XFloat {
  static constexpr int kShift = 256;
  double m = 0.0;
  std::int64_t e = 0;

  static double up() { return 0x1p256; }
  static double down() { return 0x1p-256; }

  static XFloat from_double(double x) {
    XFloat r{x, 0};
    r.normalize();
    return r;
  }
  void normalize() {
    if (m == 0.0) {
      e = 0;
      return;
    }
    while (std::abs(m) >= up()) {
      m *= down();
      ++e;
    }
    while (std::abs(m) < 1.0) {
      m *= up();
      --e;
    }
  }
  XFloat scaled(double s) const {  // this * s
    XFloat r{m * s, e};
    r.normalize();
    return r;
  }
  void add(const XFloat& b) {  // this += b
    if (b.m == 0.0) return;
    if (m == 0.0) {
      *this = b;
      return;
    }
    const std::int64_t d = e - b.e;
    if (d == 0) {
      m += b.m;
    } else if (d == 1) {
      m += b.m * down();
    } else if (d == -1) {
      m = m * down() + b.m;
      e = b.e;
    } else if (d < -1) {
      *this = b;
      return;
    } else {
      return;
    }
    normalize();
  }
  // The value times 2^(kShift * shift), as a double (0 when it underflows).
  double relative(std::int64_t ref_e) const {
    const std::int64_t d = e - ref_e;
    if (m == 0.0 || d < -3) return 0.0;
    return std::ldexp(m, static_cast<int>(kShift * d));
  }
  double to_double() const {
    return m == 0.0 ? 0.0 : std::ldexp(m, static_cast<int>(std::clamp<std::int64_t>(e, -8, 8) * kShift));
  }
  // this < b, both non-negative and normalised (the exponents order them first): no logarithm needed.
  bool less_than(const XFloat& b) const {
    if (m == 0.0 || b.m == 0.0) return m == 0.0 && b.m != 0.0;
    return e < b.e || (e == b.e && m < b.m);
  }
  double log() const { return std::log(std::abs(m)) + static_cast<double>(kShift * e) * std::log(2.0); }
};

}  // namespace hpfvva
