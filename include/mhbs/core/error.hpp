// Error types. Every error that reaches the user names where it came from
// (file and line, config key, solver call, particle or cell).
#pragma once
#include <stdexcept>
#include <string>

namespace mhbs {

/// Base of all mhbs errors; the CLI prints what() and exits non-zero.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Bad input: a config file, a --set override or a command-line value.
class ConfigError : public Error {
 public:
  using Error::Error;
};

/// A numerical failure (SUNDIALS flag, NaN, unstable step) with its context.
class SolverError : public Error {
 public:
  using Error::Error;
};

}  // namespace mhbs
