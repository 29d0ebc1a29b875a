// exp(a) in a form the compiler inlines: the forcing term's kernel loop (2, 3)
// calls exp about ten times a step, and a call to libm there makes every
// accumulator of the loop go through memory (all vector registers are
// caller-saved), besides the call and errno's wrapper.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace qdmp {

namespace detail {
constexpr int kExpTableBits = 6;
constexpr int kExpTableSize = 1 << kExpTableBits;

// 2^(j / 64), j = 0..63, each rounded once from long double.
inline const std::array<double, kExpTableSize>& exp2_table() {
  static const std::array<double, kExpTableSize> table = [] {
    std::array<double, kExpTableSize> t{};
    for (int j = 0; j < kExpTableSize; ++j) t[j] = static_cast<double>(std::exp2(static_cast<long double>(j) / kExpTableSize));
    return t;
  }();
  return table;
}
}  // namespace detail

// exp(a), within 1.5 ulp of the exact value where the result is a normal
// double (|a| < 708; measured 1.3 ulp, tests/cpp/test_basis.cpp); std::exp elsewhere,
// so that underflow, overflow, infinities and NaN behave as std::exp's.
// a = (64 m + j) ln 2 / 64 + r with |r| <= ln 2 / 128 (ln 2 / 64 in two parts,
// the first short enough that its product with an integer below 2^20 is
// exact); exp(a) = 2^m 2^(j/64) exp(r), exp(r) - 1 by its Taylor series to r^5
// (remainder below 4e-17 of exp(r)).
inline double inline_exp(double a) {
  if (!(std::abs(a) < 708.0)) return std::exp(a);
  constexpr double kN = detail::kExpTableSize;
  constexpr double kNOverLn2 = kN * 1.4426950408889634;
  constexpr double kLn2Hi = 0.693147180369123816490 / kN;    // 0x1.62e42fee00000p-1 / 64
  constexpr double kLn2Lo = 1.90821492927058770002e-10 / kN;  // (ln 2 - 0x1.62e42fee00000p-1) / 64
  constexpr double kRound = 6755399441055744.0;               // 1.5 * 2^52: t - kRound is round(a N / ln 2)
  const double t = a * kNOverLn2 + kRound;
  const double k = t - kRound;
  const double r = (a - k * kLn2Hi) - k * kLn2Lo;
  std::uint64_t bits;
  std::memcpy(&bits, &t, sizeof bits);  // the low bits of t hold k, two's complement
  const double table = detail::exp2_table()[bits & (detail::kExpTableSize - 1)];
  std::uint64_t table_bits;
  std::memcpy(&table_bits, &table, sizeof table_bits);
  // 2^m 2^(j/64): m = k >> 6 added to the table entry's exponent field (mod 2^64).
  table_bits += (bits >> detail::kExpTableBits) << 52;
  double scale;
  std::memcpy(&scale, &table_bits, sizeof scale);
  const double r2 = r * r;
  const double expm1_r = r + r2 * (0.5 + r * (1.0 / 6)) + (r2 * r2) * (1.0 / 24 + r * (1.0 / 120));
  return scale + scale * expm1_r;
}

}  // namespace qdmp
