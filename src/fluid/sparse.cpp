#include "mhbs/fluid/sparse.hpp"

#include <algorithm>
#include <cmath>

namespace mhbs::fluid {

namespace {
// Perturbation of unknown j: sqrt(machine eps) relative to its size or typical scale.
inline double fd_step(double yj, double scale) {
  return 1.4901161193847656e-08 * std::max(std::abs(yj), scale);
}
}  // namespace

CscPattern CscPattern::from_rows(int64_t n, std::vector<std::vector<int64_t>> rows) {
  std::vector<std::vector<int64_t>> cols(static_cast<size_t>(n));
  for (int64_t r = 0; r < n; ++r) {
    auto& row = rows[static_cast<size_t>(r)];
    row.push_back(r);
    std::sort(row.begin(), row.end());
    row.erase(std::unique(row.begin(), row.end()), row.end());
    for (int64_t c : row) cols[static_cast<size_t>(c)].push_back(r);
  }
  CscPattern p;
  p.n = n;
  p.colptr.assign(static_cast<size_t>(n) + 1, 0);
  for (int64_t c = 0; c < n; ++c) {
    p.colptr[static_cast<size_t>(c) + 1] =
        p.colptr[static_cast<size_t>(c)] + static_cast<int64_t>(cols[static_cast<size_t>(c)].size());
    p.rowind.insert(p.rowind.end(), cols[static_cast<size_t>(c)].begin(), cols[static_cast<size_t>(c)].end());
  }
  return p;
}

std::vector<int> color_columns(const CscPattern& p, int* ncolors) {
  const auto n = static_cast<size_t>(p.n);
  // Row -> columns adjacency.
  std::vector<std::vector<int64_t>> rowcols(n);
  for (size_t c = 0; c < n; ++c)
    for (int64_t k = p.colptr[c]; k < p.colptr[c + 1]; ++k)
      rowcols[static_cast<size_t>(p.rowind[static_cast<size_t>(k)])].push_back(static_cast<int64_t>(c));
  std::vector<int> color(n, -1);
  std::vector<int> mark;  // mark[colour] == column stamp when forbidden
  int maxc = 0;
  for (size_t c = 0; c < n; ++c) {
    for (int64_t k = p.colptr[c]; k < p.colptr[c + 1]; ++k)
      for (int64_t c2 : rowcols[static_cast<size_t>(p.rowind[static_cast<size_t>(k)])]) {
        const int col = color[static_cast<size_t>(c2)];
        if (col >= 0) {
          if (static_cast<size_t>(col) >= mark.size()) mark.resize(static_cast<size_t>(col) + 1, -1);
          mark[static_cast<size_t>(col)] = static_cast<int>(c);
        }
      }
    int chosen = 0;
    while (static_cast<size_t>(chosen) < mark.size() && mark[static_cast<size_t>(chosen)] == static_cast<int>(c)) ++chosen;
    color[c] = chosen;
    maxc = std::max(maxc, chosen + 1);
  }
  if (ncolors) *ncolors = maxc;
  return color;
}

ColoredFdJacobian::ColoredFdJacobian(CscPattern pattern, std::vector<double> scale)
    : pattern_(std::move(pattern)), scale_(std::move(scale)) {
  color_ = color_columns(pattern_, &ncolors_);
  groups_.assign(static_cast<size_t>(ncolors_), {});
  for (int64_t c = 0; c < pattern_.n; ++c) groups_[static_cast<size_t>(color_[static_cast<size_t>(c)])].push_back(c);
  ypert_.resize(static_cast<size_t>(pattern_.n));
  fpert_.resize(static_cast<size_t>(pattern_.n));
  h_.resize(static_cast<size_t>(pattern_.n));
}

void ColoredFdJacobian::compute(const Rhs& f, double t, const double* y, const double* fy,
                                double* values) {
  const auto n = static_cast<size_t>(pattern_.n);
  std::copy(y, y + n, ypert_.begin());
  for (const auto& group : groups_) {
    for (int64_t c : group) {
      const auto cu = static_cast<size_t>(c);
      const double h = fd_step(y[cu], scale_[cu]);
      ypert_[cu] = y[cu] + h;
      h_[cu] = ypert_[cu] - y[cu];  // the step actually represented
    }
    f(t, ypert_.data(), fpert_.data());
    ++rhs_evals_;
    for (int64_t c : group) {
      const auto cu = static_cast<size_t>(c);
      const double inv_h = 1.0 / h_[cu];
      for (int64_t k = pattern_.colptr[cu]; k < pattern_.colptr[cu + 1]; ++k) {
        const auto r = static_cast<size_t>(pattern_.rowind[static_cast<size_t>(k)]);
        values[k] = (fpert_[r] - fy[r]) * inv_h;
      }
      ypert_[cu] = y[cu];
    }
  }
}

std::vector<double> dense_fd_jacobian(const ColoredFdJacobian::Rhs& f, double t,
                                      const std::vector<double>& y,
                                      const std::vector<double>& scale) {
  const size_t n = y.size();
  std::vector<double> J(n * n), f0(n), f1(n), yp = y;
  f(t, y.data(), f0.data());
  for (size_t c = 0; c < n; ++c) {
    const double h0 = fd_step(y[c], scale[c]);
    yp[c] = y[c] + h0;
    const double h = yp[c] - y[c];
    f(t, yp.data(), f1.data());
    for (size_t r = 0; r < n; ++r) J[c * n + r] = (f1[r] - f0[r]) / h;
    yp[c] = y[c];
  }
  return J;
}

}  // namespace mhbs::fluid
