// Sparse Jacobian structure (CSC, every diagonal entry present) and a column-coloured
// finite-difference approximation of it: one RHS evaluation per colour instead of per column.
#pragma once
#include <cstdint>
#include <functional>
#include <vector>

namespace mhbs::fluid {

/// Compressed sparse column pattern; row indices ascending within each column.
struct CscPattern {
  int64_t n = 0;
  std::vector<int64_t> colptr;  ///< size n+1
  std::vector<int64_t> rowind;  ///< size nnz
  int64_t nnz() const { return static_cast<int64_t>(rowind.size()); }
  /// Build from per-row column lists (any order; duplicates removed; diagonal added).
  static CscPattern from_rows(int64_t n, std::vector<std::vector<int64_t>> rows);
};

/// Greedy distance-2 colouring: no two columns of one colour share a row.
std::vector<int> color_columns(const CscPattern& p, int* ncolors);

/// J = df/dy by coloured forward differences.
class ColoredFdJacobian {
 public:
  using Rhs = std::function<void(double t, const double* y, double* f)>;
  ColoredFdJacobian() = default;
  ColoredFdJacobian(CscPattern pattern, std::vector<double> scale);

  /// values[k] is the entry of pattern.rowind[k] in its column. `fy` = f(t, y).
  void compute(const Rhs& f, double t, const double* y, const double* fy, double* values);
  const CscPattern& pattern() const { return pattern_; }
  int ncolors() const { return ncolors_; }
  long rhs_evals() const { return rhs_evals_; }

 private:
  CscPattern pattern_;
  std::vector<double> scale_;  // typical magnitude per unknown, sets the perturbation
  std::vector<int> color_;
  std::vector<std::vector<int64_t>> groups_;
  int ncolors_ = 0;
  long rhs_evals_ = 0;
  std::vector<double> ypert_, fpert_, h_;
};

/// Dense forward-difference Jacobian (tests only): column-major n x n.
std::vector<double> dense_fd_jacobian(const ColoredFdJacobian::Rhs& f, double t,
                                      const std::vector<double>& y,
                                      const std::vector<double>& scale);

}  // namespace mhbs::fluid
