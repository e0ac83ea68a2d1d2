// A double that counts what is done with it, for counting the FLOPs of one
// controller step exactly: the controllers are templated on the model's scalar
// type, so PlanarChain<Counted, N> runs the very same code path as
// PlanarChain<double, N> (without SIMD), and every + - * / on a Counted
// increments a global counter.
//
// FLOP, as in the OSFTDE paper (and its ref. [22]): one of the four arithmetic
// operations + - * /. Everything else is counted separately and is not a FLOP:
// sqrt, sin, cos, atan2 (the "transcendentals"), abs, negation, comparisons.
// Host-side measurement code (targets/bench_cycle, tests/unit/test_flop_count.cpp),
// not firmware code. A count does not depend on the optimisation level (every
// operation is a call with a side effect on the tally), so the counting code
// may be compiled at -O0.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>

#include <Eigen/Core>

namespace osftde::sim {

struct OpCounts {
  std::uint64_t add = 0, sub = 0, mul = 0, div = 0;     // FLOPs
  std::uint64_t sqrt = 0, sin = 0, cos = 0, atan2 = 0;  // transcendentals
  std::uint64_t abs = 0, neg = 0, cmp = 0;               // neither

  std::uint64_t flops() const { return add + sub + mul + div; }
  std::uint64_t transcendentals() const { return sqrt + sin + cos + atan2; }

  OpCounts operator-(const OpCounts& o) const {
    OpCounts d;
    d.add = add - o.add; d.sub = sub - o.sub; d.mul = mul - o.mul; d.div = div - o.div;
    d.sqrt = sqrt - o.sqrt; d.sin = sin - o.sin; d.cos = cos - o.cos; d.atan2 = atan2 - o.atan2;
    d.abs = abs - o.abs; d.neg = neg - o.neg; d.cmp = cmp - o.cmp;
    return d;
  }
  OpCounts& operator+=(const OpCounts& o) {
    add += o.add; sub += o.sub; mul += o.mul; div += o.div;
    sqrt += o.sqrt; sin += o.sin; cos += o.cos; atan2 += o.atan2;
    abs += o.abs; neg += o.neg; cmp += o.cmp;
    return *this;
  }
};

// The one global tally (single-threaded benchmark).
inline OpCounts g_ops{};

class Counted {
 public:
  constexpr Counted() = default;
  // Implicit, like a double literal: the core writes Scalar(2), Scalar(1e3), ...
  constexpr Counted(double v) : v_(v) {}  // NOLINT(google-explicit-constructor)
  explicit constexpr operator double() const { return v_; }
  constexpr double value() const { return v_; }  // read without counting

  Counted& operator+=(const Counted& b) { ++g_ops.add; v_ += b.v_; return *this; }
  Counted& operator-=(const Counted& b) { ++g_ops.sub; v_ -= b.v_; return *this; }
  Counted& operator*=(const Counted& b) { ++g_ops.mul; v_ *= b.v_; return *this; }
  Counted& operator/=(const Counted& b) { ++g_ops.div; v_ /= b.v_; return *this; }

  friend Counted operator+(const Counted& a, const Counted& b) { ++g_ops.add; return Counted(a.v_ + b.v_); }
  friend Counted operator-(const Counted& a, const Counted& b) { ++g_ops.sub; return Counted(a.v_ - b.v_); }
  friend Counted operator*(const Counted& a, const Counted& b) { ++g_ops.mul; return Counted(a.v_ * b.v_); }
  friend Counted operator/(const Counted& a, const Counted& b) { ++g_ops.div; return Counted(a.v_ / b.v_); }
  friend Counted operator-(const Counted& a) { ++g_ops.neg; return Counted(-a.v_); }
  friend Counted operator+(const Counted& a) { return a; }

  friend bool operator==(const Counted& a, const Counted& b) { ++g_ops.cmp; return a.v_ == b.v_; }
  friend bool operator!=(const Counted& a, const Counted& b) { ++g_ops.cmp; return a.v_ != b.v_; }
  friend bool operator<(const Counted& a, const Counted& b) { ++g_ops.cmp; return a.v_ < b.v_; }
  friend bool operator<=(const Counted& a, const Counted& b) { ++g_ops.cmp; return a.v_ <= b.v_; }
  friend bool operator>(const Counted& a, const Counted& b) { ++g_ops.cmp; return a.v_ > b.v_; }
  friend bool operator>=(const Counted& a, const Counted& b) { ++g_ops.cmp; return a.v_ >= b.v_; }

 private:
  double v_ = 0.0;
};

// Math functions, found by argument-dependent lookup from the core
// (`using std::sin; sin(x)`) and from Eigen's numext (`EIGEN_USING_STD(sqrt)`).
inline Counted sqrt(const Counted& x) { ++g_ops.sqrt; return Counted(std::sqrt(x.value())); }
inline Counted sin(const Counted& x) { ++g_ops.sin; return Counted(std::sin(x.value())); }
inline Counted cos(const Counted& x) { ++g_ops.cos; return Counted(std::cos(x.value())); }
inline Counted atan2(const Counted& y, const Counted& x) {
  ++g_ops.atan2;
  return Counted(std::atan2(y.value(), x.value()));
}
inline Counted abs(const Counted& x) { ++g_ops.abs; return Counted(std::fabs(x.value())); }
inline Counted fabs(const Counted& x) { return abs(x); }
inline Counted min(const Counted& a, const Counted& b) { ++g_ops.cmp; return b.value() < a.value() ? b : a; }
inline Counted max(const Counted& a, const Counted& b) { ++g_ops.cmp; return a.value() < b.value() ? b : a; }
inline bool isfinite(const Counted& x) { return std::isfinite(x.value()); }
inline bool isnan(const Counted& x) { return std::isnan(x.value()); }
inline bool isinf(const Counted& x) { return std::isinf(x.value()); }

// Operations done by f(), e.g. counted_ops([&] { controller.step(m, refs); }).
template <typename F>
OpCounts counted_ops(F&& f) {
  const OpCounts before = g_ops;
  f();
  return g_ops - before;
}

// Table II of the OSFTDE paper: FLOPs of one control-torque evaluation of the
// OSF (eqs. 34-37) and of OSFTDE (16-17) for k tasks of m DOFs each on n joints.
// The formulas leave out the model evaluation (A(q), b, g, J-dot), see the
// README; for tasks of unequal size the benchmark evaluates them with m = the
// mean task dimension.
inline double table2_osf_flops(double n, double k, double m) {
  return 0.7 * n * n * n + ((7 * k - 3) * m + 0.5 * k + 1.5) * n * n +
         (4 * k * m * m + 10 * k * m + 0.5 * k - 0.5) * n + k * m * m * m + 3 * k * m * m - k * m;
}
inline double table2_osftde_flops(double n, double k, double m) {
  return ((7 * k - 3) * m + 0.5 * k - 0.5) * n * n + (4 * k * m * m + 2 * k * m - 0.5 * (k + 1)) * n +
         k * m * m * m + 3 * k * m * m + 2 * k * m;
}

}  // namespace osftde::sim

namespace std {
template <>
class numeric_limits<osftde::sim::Counted> {
 public:
  static constexpr bool is_specialized = true;
  static constexpr bool is_signed = true;
  static constexpr bool is_integer = false;
  static constexpr bool is_exact = false;
  static constexpr bool has_infinity = true;
  static constexpr bool has_quiet_NaN = true;
  static constexpr bool has_signaling_NaN = true;
  static constexpr bool is_iec559 = true;
  static constexpr bool is_bounded = true;
  static constexpr int digits = numeric_limits<double>::digits;
  static constexpr int digits10 = numeric_limits<double>::digits10;
  static constexpr int max_digits10 = numeric_limits<double>::max_digits10;
  static constexpr int radix = 2;
  static constexpr int min_exponent = numeric_limits<double>::min_exponent;
  static constexpr int max_exponent = numeric_limits<double>::max_exponent;
  static constexpr osftde::sim::Counted min() noexcept { return numeric_limits<double>::min(); }
  static constexpr osftde::sim::Counted max() noexcept { return numeric_limits<double>::max(); }
  static constexpr osftde::sim::Counted lowest() noexcept { return numeric_limits<double>::lowest(); }
  static constexpr osftde::sim::Counted epsilon() noexcept { return numeric_limits<double>::epsilon(); }
  static constexpr osftde::sim::Counted round_error() noexcept { return numeric_limits<double>::round_error(); }
  static constexpr osftde::sim::Counted infinity() noexcept { return numeric_limits<double>::infinity(); }
  static constexpr osftde::sim::Counted quiet_NaN() noexcept { return numeric_limits<double>::quiet_NaN(); }
  static constexpr osftde::sim::Counted signaling_NaN() noexcept { return numeric_limits<double>::signaling_NaN(); }
  static constexpr osftde::sim::Counted denorm_min() noexcept { return numeric_limits<double>::denorm_min(); }
};
}  // namespace std

namespace Eigen {
template <>
struct NumTraits<osftde::sim::Counted> : GenericNumTraits<osftde::sim::Counted> {
  using Real = osftde::sim::Counted;
  using NonInteger = osftde::sim::Counted;
  using Nested = osftde::sim::Counted;
  using Literal = osftde::sim::Counted;
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 1,
  };
  static inline Real epsilon() { return std::numeric_limits<double>::epsilon(); }
  static inline Real dummy_precision() { return NumTraits<double>::dummy_precision(); }
  static inline Real highest() { return std::numeric_limits<double>::max(); }
  static inline Real lowest() { return std::numeric_limits<double>::lowest(); }
  static inline Real infinity() { return std::numeric_limits<double>::infinity(); }
  static inline Real quiet_NaN() { return std::numeric_limits<double>::quiet_NaN(); }
  static inline int digits10() { return std::numeric_limits<double>::digits10; }
  static inline int digits() { return std::numeric_limits<double>::digits; }
  static inline int min_exponent() { return std::numeric_limits<double>::min_exponent; }
  static inline int max_exponent() { return std::numeric_limits<double>::max_exponent; }
};
}  // namespace Eigen
