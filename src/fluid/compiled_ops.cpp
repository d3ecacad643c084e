#include "mhbs/fluid/compiled_ops.hpp"

#include <algorithm>
#include <cmath>

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_sparse.h>

// Each operation is the serial vector's, with its special cases (they decide the rounding:
// N_VLinearSum with a == b computes a (x + y), not a x + a y). The element-wise loops vectorize;
// the reductions keep one sequential sum. Aliasing (z == x or z == y) is allowed, as in the
// library: every element is read before it is written.
namespace mhbs::fluid {
namespace {

using Real = sunrealtype;
using Index = sunindextype;

inline Index len(N_Vector v) { return NV_LENGTH_S(v); }
inline Real* dat(N_Vector v) { return NV_DATA_S(v); }

// y <- a x + y
void axpy(Real a, N_Vector x, N_Vector y) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real* yd = dat(y);
  if (a == 1.0) {
    for (Index i = 0; i < n; ++i) yd[i] += xd[i];
  } else if (a == -1.0) {
    for (Index i = 0; i < n; ++i) yd[i] -= xd[i];
  } else {
    for (Index i = 0; i < n; ++i) yd[i] += a * xd[i];
  }
}

// z = a x + b y, with the library's cases in its order
void linear_sum(Real a, N_Vector x, Real b, N_Vector y, N_Vector z) {
  if (b == 1.0 && z == y) return axpy(a, x, y);
  if (a == 1.0 && z == x) return axpy(b, y, x);
  const Index n = len(x);
  const Real *xd = dat(x), *yd = dat(y);
  Real* zd = dat(z);
  if (a == 1.0 && b == 1.0) {
    for (Index i = 0; i < n; ++i) zd[i] = xd[i] + yd[i];
    return;
  }
  if ((a == 1.0 && b == -1.0) || (a == -1.0 && b == 1.0)) {
    // z = plus - minus
    const Real* p = a == 1.0 ? xd : yd;
    const Real* m = a == 1.0 ? yd : xd;
    for (Index i = 0; i < n; ++i) zd[i] = p[i] - m[i];
    return;
  }
  if (a == 1.0 || b == 1.0) {
    // z = c v + w, with w the vector whose coefficient is 1
    const Real c = a == 1.0 ? b : a;
    const Real* v = a == 1.0 ? yd : xd;
    const Real* w = a == 1.0 ? xd : yd;
    for (Index i = 0; i < n; ++i) zd[i] = c * v[i] + w[i];
    return;
  }
  if (a == -1.0 || b == -1.0) {
    // z = c v - w, with w the vector whose coefficient is -1
    const Real c = a == -1.0 ? b : a;
    const Real* v = a == -1.0 ? yd : xd;
    const Real* w = a == -1.0 ? xd : yd;
    for (Index i = 0; i < n; ++i) zd[i] = c * v[i] - w[i];
    return;
  }
  if (a == b) {
    for (Index i = 0; i < n; ++i) zd[i] = a * (xd[i] + yd[i]);
    return;
  }
  if (a == -b) {
    for (Index i = 0; i < n; ++i) zd[i] = a * (xd[i] - yd[i]);
    return;
  }
  for (Index i = 0; i < n; ++i) zd[i] = a * xd[i] + b * yd[i];
}

void constant(Real c, N_Vector z) { std::fill(dat(z), dat(z) + len(z), c); }

void prod(N_Vector x, N_Vector y, N_Vector z) {
  const Index n = len(x);
  const Real *xd = dat(x), *yd = dat(y);
  Real* zd = dat(z);
  for (Index i = 0; i < n; ++i) zd[i] = xd[i] * yd[i];
}

void divide(N_Vector x, N_Vector y, N_Vector z) {
  const Index n = len(x);
  const Real *xd = dat(x), *yd = dat(y);
  Real* zd = dat(z);
  for (Index i = 0; i < n; ++i) zd[i] = xd[i] / yd[i];
}

void scale(Real c, N_Vector x, N_Vector z) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real* zd = dat(z);
  if (z == x) {
    for (Index i = 0; i < n; ++i) zd[i] *= c;
  } else if (c == 1.0) {
    std::copy(xd, xd + n, zd);
  } else if (c == -1.0) {
    for (Index i = 0; i < n; ++i) zd[i] = -xd[i];
  } else {
    for (Index i = 0; i < n; ++i) zd[i] = c * xd[i];
  }
}

void abs_value(N_Vector x, N_Vector z) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real* zd = dat(z);
  for (Index i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]);
}

void inverse(N_Vector x, N_Vector z) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real* zd = dat(z);
  for (Index i = 0; i < n; ++i) zd[i] = 1.0 / xd[i];
}

void add_const(N_Vector x, Real b, N_Vector z) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real* zd = dat(z);
  for (Index i = 0; i < n; ++i) zd[i] = xd[i] + b;
}

Real dot(N_Vector x, N_Vector y) {
  const Index n = len(x);
  const Real *xd = dat(x), *yd = dat(y);
  Real s = 0.0;
  for (Index i = 0; i < n; ++i) s += xd[i] * yd[i];
  return s;
}

Real max_norm(N_Vector x) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real m = 0.0;
  for (Index i = 0; i < n; ++i)
    if (std::fabs(xd[i]) > m) m = std::fabs(xd[i]);
  return m;
}

// sum (x w)^2, in index order
Real wsqr_sum(N_Vector x, N_Vector w) {
  const Index n = len(x);
  const Real *xd = dat(x), *wd = dat(w);
  Real s = 0.0;
  for (Index i = 0; i < n; ++i) {
    const Real p = xd[i] * wd[i];
    s += p * p;
  }
  return s;
}

// sqrt(sum (x w)^2 / N), 0 for a non-positive sum (SUNRsqrt)
Real wrms_norm(N_Vector x, N_Vector w) {
  const Real q = wsqr_sum(x, w) / static_cast<Real>(len(x));
  return q <= 0.0 ? 0.0 : std::sqrt(q);
}

Real min_value(N_Vector x) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real m = xd[0];
  for (Index i = 1; i < n; ++i)
    if (xd[i] < m) m = xd[i];
  return m;
}

void compare(Real c, N_Vector x, N_Vector z) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real* zd = dat(z);
  for (Index i = 0; i < n; ++i) zd[i] = std::fabs(xd[i]) >= c ? 1.0 : 0.0;
}

// z = 1/x where x != 0 (z keeps its value where x == 0); false if some x == 0
sunbooleantype inv_test(N_Vector x, N_Vector z) {
  const Index n = len(x);
  const Real* xd = dat(x);
  Real* zd = dat(z);
  sunbooleantype none = SUNTRUE;
  for (Index i = 0; i < n; ++i) {
    if (xd[i] == 0.0) none = SUNFALSE;
    else zd[i] = 1.0 / xd[i];
  }
  return none;
}

// ---- CSC sparse matrix ----

bool plain_csc(SUNMatrix A) {
  return SUNMatGetID(A) == SUNMATRIX_SPARSE && SM_SPARSETYPE_S(A) == CSC_MAT && SM_INDEXPTRS_S(A) &&
         SM_INDEXVALS_S(A) && SM_DATA_S(A);
}

int zero_csc(SUNMatrix A) {
  if (!plain_csc(A)) return SUNMatZero_Sparse(A);
  const Index nnz = SM_NNZ_S(A);
  std::fill(SM_DATA_S(A), SM_DATA_S(A) + nnz, 0.0);
  std::fill(SM_INDEXVALS_S(A), SM_INDEXVALS_S(A) + nnz, Index{0});
  std::fill(SM_INDEXPTRS_S(A), SM_INDEXPTRS_S(A) + SM_NP_S(A) + 1, Index{0});
  return SUNMAT_SUCCESS;
}

// B = A: A's entries, then zeros to B's capacity (as zero-then-copy leaves it)
int copy_csc(SUNMatrix A, SUNMatrix B) {
  if (!plain_csc(A) || !plain_csc(B) || SM_ROWS_S(A) != SM_ROWS_S(B) || SM_COLUMNS_S(A) != SM_COLUMNS_S(B))
    return SUNMatCopy_Sparse(A, B);
  const Index np = SM_NP_S(A), nz = SM_INDEXPTRS_S(A)[np];
  if (SM_NNZ_S(B) < nz) return SUNMatCopy_Sparse(A, B);
  const Index cap = SM_NNZ_S(B);
  std::copy(SM_DATA_S(A), SM_DATA_S(A) + nz, SM_DATA_S(B));
  std::fill(SM_DATA_S(B) + nz, SM_DATA_S(B) + cap, 0.0);
  std::copy(SM_INDEXVALS_S(A), SM_INDEXVALS_S(A) + nz, SM_INDEXVALS_S(B));
  std::fill(SM_INDEXVALS_S(B) + nz, SM_INDEXVALS_S(B) + cap, Index{0});
  std::copy(SM_INDEXPTRS_S(A), SM_INDEXPTRS_S(A) + np, SM_INDEXPTRS_S(B));
  SM_INDEXPTRS_S(B)[np] = nz;
  return SUNMAT_SUCCESS;
}

// A = c A + I in place when every diagonal entry is stored; otherwise the library rebuilds A
int scale_add_identity_csc(Real c, SUNMatrix A) {
  if (!plain_csc(A)) return SUNMatScaleAddI_Sparse(c, A);
  const Index nd = std::min(SM_ROWS_S(A), SM_COLUMNS_S(A));
  const Index* p = SM_INDEXPTRS_S(A);
  const Index* r = SM_INDEXVALS_S(A);
  for (Index j = 0; j < nd; ++j)
    if (std::find(r + p[j], r + p[j + 1], j) == r + p[j + 1]) return SUNMatScaleAddI_Sparse(c, A);
  Real* x = SM_DATA_S(A);
  const Index nc = SM_COLUMNS_S(A);
  for (Index j = 0; j < nc; ++j)
    for (Index k = p[j]; k < p[j + 1]; ++k) x[k] = r[k] == j ? c * x[k] + 1.0 : c * x[k];
  return SUNMAT_SUCCESS;
}

SUNMatrix clone_csc(SUNMatrix A) {
  SUNMatrix B = SUNMatClone_Sparse(A);
  if (B) use_compiled_sparse_ops(B);
  return B;
}

}  // namespace

void use_compiled_vector_ops(N_Vector v) {
  if (N_VGetVectorID(v) != SUNDIALS_NVEC_SERIAL) return;
  N_Vector_Ops o = v->ops;
  o->nvlinearsum = linear_sum;
  o->nvconst = constant;
  o->nvprod = prod;
  o->nvdiv = divide;
  o->nvscale = scale;
  o->nvabs = abs_value;
  o->nvinv = inverse;
  o->nvaddconst = add_const;
  o->nvdotprod = dot;
  o->nvdotprodlocal = dot;
  o->nvmaxnorm = max_norm;
  o->nvmaxnormlocal = max_norm;
  o->nvwrmsnorm = wrms_norm;
  o->nvwsqrsumlocal = wsqr_sum;
  o->nvmin = min_value;
  o->nvminlocal = min_value;
  o->nvcompare = compare;
  o->nvinvtest = inv_test;
  o->nvinvtestlocal = inv_test;
}

bool has_compiled_vector_ops(N_Vector v) {
  const N_Vector_Ops o = v->ops;
  return o->nvlinearsum == linear_sum && o->nvconst == constant && o->nvprod == prod && o->nvdiv == divide &&
         o->nvscale == scale && o->nvabs == abs_value && o->nvinv == inverse && o->nvaddconst == add_const &&
         o->nvdotprod == dot && o->nvdotprodlocal == dot && o->nvmaxnorm == max_norm && o->nvmaxnormlocal == max_norm &&
         o->nvwrmsnorm == wrms_norm && o->nvwsqrsumlocal == wsqr_sum && o->nvmin == min_value &&
         o->nvminlocal == min_value && o->nvcompare == compare && o->nvinvtest == inv_test && o->nvinvtestlocal == inv_test;
}

bool has_compiled_sparse_ops(SUNMatrix A) {
  return A->ops->zero == zero_csc && A->ops->copy == copy_csc && A->ops->scaleaddi == scale_add_identity_csc &&
         A->ops->clone == clone_csc;
}

void use_compiled_sparse_ops(SUNMatrix A) {
  if (!plain_csc(A)) return;
  A->ops->zero = zero_csc;
  A->ops->copy = copy_csc;
  A->ops->scaleaddi = scale_add_identity_csc;
  A->ops->clone = clone_csc;
}

}  // namespace mhbs::fluid
