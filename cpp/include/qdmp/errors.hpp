// The exception types of qdmp (a rejected input, a failed file) and the checks that raise them.
#pragma once

#include <Eigen/Core>
#include <cmath>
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
  if (!std::isfinite(value)) fail(argument, "must be finite, got " + std::to_string(value));
}

inline void require_positive(double value, const char* argument) {
  if (!(std::isfinite(value) && value > 0.0)) fail(argument, "must be a finite number > 0, got " + std::to_string(value));
}

template <class Derived>
void require_all_finite(const Derived& values, const char* argument) {
  for (Eigen::Index r = 0; r < values.rows(); ++r)
    for (Eigen::Index c = 0; c < values.cols(); ++c)
      if (!std::isfinite(values(r, c)))
        throw InvalidArgument(argument, "contains NaN or Inf at row " + std::to_string(r) +
                                            ", column " + std::to_string(c));
}

}  // namespace qdmp
