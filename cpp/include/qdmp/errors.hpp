// The exception types of qdmp (a rejected input, a failed file) and the checks that raise them.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace qdmp {

// Every rejected input throws InvalidArgument. It derives from
// std::invalid_argument, which pybind11 turns into Python's ValueError. The
// message always starts with the argument's name: "q: row 3 has norm 1.2 ...".
class InvalidArgument : public std::invalid_argument {
 public:
  InvalidArgument(const std::string& argument, const std::string& what)
      : std::invalid_argument(argument + ": " + what), argument_(argument) {}
  const std::string& argument() const noexcept { return argument_; }

 private:
  std::string argument_;
};

// A file could not be read or written (missing, permissions, disk full):
// not a bad argument but a failure of the file system. Python: OSError.
class FileError : public std::runtime_error {
 public:
  FileError(const std::string& path, const std::string& what, int error_number = 0)
      : std::runtime_error(path + ": " + what), error_number_(error_number) {}
  int error_number() const noexcept { return error_number_; }

 private:
  int error_number_;
};

// A run whose state is no longer finite (a diverged integration: gains or
// inputs past what the integrator can carry). The step throws it instead of
// returning a non-finite sample; the run needs reset(). Python: RuntimeError.
class Diverged : public std::runtime_error {
 public:
  explicit Diverged(const std::string& what) : std::runtime_error(what) {}
};

// A number for a message, in the shortest of fixed or exponent form with six
// significant digits: std::to_string's fixed six decimals print 1e-7 as
// 0.000000 and 1e300 as 301 digits.
inline std::string number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

[[noreturn]] inline void fail(const char* argument, const std::string& what) {
  throw InvalidArgument(argument, what);
}

// The checks build their message only on failure, so that they cost nothing
// and allocate nothing in a control loop. A message that needs formatting is
// written `if (!condition) fail(argument, ...)` at the call site.
inline void require(bool condition, const char* argument, const char* what) {
  if (!condition) fail(argument, what);
}

inline void require_finite(double value, const char* argument) {
  if (!std::isfinite(value)) fail(argument, "must be finite, got " + number_text(value));
}

inline void require_positive(double value, const char* argument) {
  if (!(std::isfinite(value) && value > 0.0)) fail(argument, "must be a finite number > 0, got " + number_text(value));
}

// A count in lo..hi ("must be in 1..2000, got 0").
inline void require_in_range(long value, long lo, long hi, const char* argument) {
  if (!(value >= lo && value <= hi))
    fail(argument, "must be in " + std::to_string(lo) + ".." + std::to_string(hi) + ", got " + std::to_string(value));
}

// A gain in (0, most]: finite, positive and at most `most`, which the
// caller's comment derives from what the integrator can carry.
inline void require_gain(double value, double most, const char* argument) {
  if (!(std::isfinite(value) && value > 0.0 && value <= most))
    fail(argument, "must be a finite number in (0, " + number_text(most) + "], got " + number_text(value));
}

// The largest magnitude of a vector input (a position, a velocity, a coupling
// term, a goal): 1e9 is beyond any robot in SI units, and below it the
// products the dynamics form with gains up to kMaxGain (alpha_z beta_z e,
// the squared distances of (26) and (27)) stay far inside the doubles; 1e300
// would overflow to Inf within a step.
constexpr double kMaxMagnitude = 1e9;

template <class Derived>
void require_all_finite(const Derived& values, const char* argument) {
  for (Eigen::Index r = 0; r < values.rows(); ++r)
    for (Eigen::Index c = 0; c < values.cols(); ++c)
      if (!std::isfinite(values(r, c)))
        throw InvalidArgument(argument, "contains NaN or Inf at row " + std::to_string(r) +
                                            ", column " + std::to_string(c));
}

// Whether every entry is finite and within +-kMaxMagnitude.
template <class Derived>
bool all_bounded(const Derived& values) {
  return (values.array().abs() <= kMaxMagnitude).all();
}

// Finite and each entry within +-kMaxMagnitude.
template <class Derived>
void require_all_bounded(const Derived& values, const char* argument) {
  require_all_finite(values, argument);
  for (Eigen::Index r = 0; r < values.rows(); ++r)
    for (Eigen::Index c = 0; c < values.cols(); ++c)
      if (!(std::abs(values(r, c)) <= kMaxMagnitude))
        throw InvalidArgument(argument, "entry " + std::to_string(values.cols() == 1 ? r : r * values.cols() + c) + " is " +
                                            number_text(values(r, c)) + ", beyond +-" + number_text(kMaxMagnitude) +
                                            ": no pose, velocity or coupling term is that large");
}

}  // namespace qdmp
