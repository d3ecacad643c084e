// The compiled vector and sparse-matrix operations (compiled_ops.hpp) against the SUNDIALS
// library's own serial ones: the same bits for every special case of the coefficients and of
// aliasing, so swapping them cannot change a result.
#include <doctest/doctest.h>

#include <cstring>
#include <random>
#include <vector>

#include <nvector/nvector_serial.h>
#include <sunmatrix/sunmatrix_sparse.h>

#include "mhbs/fluid/compiled_ops.hpp"
#include "mhbs/fluid/sundials_compat.hpp"

using namespace mhbs::fluid;

namespace {

struct Context {
  SUNContext ctx = nullptr;
  Context() { compat::context_create(&ctx); }
  ~Context() { SUNContext_Free(&ctx); }
};

// Three vectors x, y, z with the given data, with the library's or the compiled operations.
struct Set {
  N_Vector v[3];
  Set(SUNContext ctx, const std::vector<double> (&d)[3], bool compiled) {
    const auto n = static_cast<sunindextype>(d[0].size());
    v[0] = N_VNew_Serial(n, ctx);
    if (compiled) use_compiled_vector_ops(v[0]);
    v[1] = N_VClone(v[0]);  // a clone inherits the operations, as CVODE's work vectors do
    v[2] = N_VClone(v[0]);
    // the comparison means something only if the operations differ in fact (else it would compare
    // the library with itself)
    for (auto* w : v) REQUIRE(has_compiled_vector_ops(w) == compiled);
    for (int k = 0; k < 3; ++k) std::memcpy(N_VGetArrayPointer(v[k]), d[k].data(), d[k].size() * sizeof(double));
  }
  ~Set() {
    for (auto* w : v) N_VDestroy(w);
  }
};

bool same_bits(const Set& a, const Set& b) {
  const auto n = static_cast<size_t>(N_VGetLength(a.v[0]));
  for (int k = 0; k < 3; ++k)
    if (std::memcmp(N_VGetArrayPointer(a.v[k]), N_VGetArrayPointer(b.v[k]), n * sizeof(double)) != 0) return false;
  return true;
}
bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

std::vector<double> draw(std::mt19937& rng, size_t n, bool with_zeros) {
  std::normal_distribution<double> g(0.0, 3.0);
  std::vector<double> d(n);
  for (size_t i = 0; i < n; ++i) d[i] = (with_zeros && i % 7 == 3) ? 0.0 : g(rng);
  return d;
}

}  // namespace

TEST_CASE("fluid: the compiled vector operations give the library's bits in every special case") {
  Context c;
  std::mt19937 rng(11);
  const size_t n = 41;  // not a multiple of any vector width
  const std::vector<double> d[3] = {draw(rng, n, false), draw(rng, n, true), draw(rng, n, false)};
  const double coefs[] = {1.0, -1.0, 0.37, -2.1, 0.0};
  int cases = 0;
  // each operation on fresh copies of x, y, z; `alias` 0: z separate, 1: z = x, 2: z = y
  auto run = [&](auto op) {
    Set lib(c.ctx, d, false), ours(c.ctx, d, true);
    const auto rl = op(lib), ro = op(ours);
    ++cases;
    return same_bits(lib, ours) && same_bits(static_cast<double>(rl), static_cast<double>(ro));
  };
  for (double a : coefs)
    for (double b : {1.0, -1.0, 0.37, -0.37, -2.1, 0.0, a, -a})
      for (int alias = 0; alias < 3; ++alias) {
        CAPTURE(a);
        CAPTURE(b);
        CAPTURE(alias);
        CHECK(run([&](Set& s) {
          N_VLinearSum(a, s.v[0], b, s.v[1], s.v[alias == 0 ? 2 : alias - 1]);
          return 0;
        }));
      }
  for (double a : coefs)
    for (int alias = 0; alias < 2; ++alias) {
      CAPTURE(a);
      CAPTURE(alias);
      CHECK(run([&](Set& s) { N_VScale(a, s.v[0], s.v[alias == 0 ? 2 : 0]); return 0; }));
      CHECK(run([&](Set& s) { N_VAddConst(s.v[0], a, s.v[alias == 0 ? 2 : 0]); return 0; }));
      CHECK(run([&](Set& s) { N_VConst(a, s.v[2]); return 0; }));
      CHECK(run([&](Set& s) { N_VCompare(std::abs(a), s.v[1], s.v[alias == 0 ? 2 : 1]); return 0; }));
    }
  for (int alias = 0; alias < 2; ++alias) {
    CAPTURE(alias);
    CHECK(run([&](Set& s) { N_VProd(s.v[0], s.v[1], s.v[alias == 0 ? 2 : 0]); return 0; }));
    CHECK(run([&](Set& s) { N_VDiv(s.v[1], s.v[0], s.v[alias == 0 ? 2 : 1]); return 0; }));
    CHECK(run([&](Set& s) { N_VAbs(s.v[1], s.v[alias == 0 ? 2 : 1]); return 0; }));
    CHECK(run([&](Set& s) { N_VInv(s.v[0], s.v[alias == 0 ? 2 : 0]); return 0; }));
    // y holds zeros: false, and z keeps its old value there
    CHECK(run([&](Set& s) { return N_VInvTest(s.v[1], s.v[alias == 0 ? 2 : 1]); }));
    CHECK(run([&](Set& s) { return N_VInvTest(s.v[0], s.v[alias == 0 ? 2 : 0]); }));
  }
  CHECK(run([&](Set& s) { return N_VDotProd(s.v[0], s.v[1]); }));
  CHECK(run([&](Set& s) { return N_VMaxNorm(s.v[1]); }));
  CHECK(run([&](Set& s) { return N_VWrmsNorm(s.v[0], s.v[2]); }));
  CHECK(run([&](Set& s) { return N_VWSqrSumLocal(s.v[1], s.v[2]); }));
  CHECK(run([&](Set& s) { return N_VMin(s.v[2]); }));
  CHECK(run([&](Set& s) { N_VConst(0.0, s.v[0]); return N_VWrmsNorm(s.v[0], s.v[2]); }));  // SUNRsqrt(0)
  CHECK(cases == 178);  // every case above ran
}

namespace {
// An n x n CSC matrix with random entries; `diagonal` false leaves column 2's diagonal out.
SUNMatrix random_csc(SUNContext ctx, int n, bool diagonal, std::mt19937& rng, sunindextype spare) {
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  std::vector<sunindextype> ptr{0}, row;
  std::vector<double> val;
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i)
      if ((i == j && (diagonal || j != 2)) || (i + 2 * j) % 5 == 1) {
        row.push_back(i);
        val.push_back(u(rng));
      }
    ptr.push_back(static_cast<sunindextype>(row.size()));
  }
  SUNMatrix A = SUNSparseMatrix(n, n, static_cast<sunindextype>(row.size()) + spare, CSC_MAT, ctx);
  std::copy(ptr.begin(), ptr.end(), SUNSparseMatrix_IndexPointers(A));
  std::copy(row.begin(), row.end(), SUNSparseMatrix_IndexValues(A));
  std::copy(val.begin(), val.end(), SUNSparseMatrix_Data(A));
  return A;
}
SUNMatrix twin(SUNMatrix A, bool compiled) {
  SUNMatrix B = SUNMatClone(A);
  SUNMatCopy(A, B);
  if (compiled) use_compiled_sparse_ops(B);
  REQUIRE(has_compiled_sparse_ops(B) == compiled);
  return B;
}
// the whole storage: shape, capacity, pointers, rows and values
bool same_bits(SUNMatrix A, SUNMatrix B) {
  const sunindextype nnz = SUNSparseMatrix_NNZ(A), np = SUNSparseMatrix_NP(A);
  return nnz == SUNSparseMatrix_NNZ(B) && np == SUNSparseMatrix_NP(B) &&
         std::memcmp(SUNSparseMatrix_IndexPointers(A), SUNSparseMatrix_IndexPointers(B), (np + 1) * sizeof(sunindextype)) == 0 &&
         std::memcmp(SUNSparseMatrix_IndexValues(A), SUNSparseMatrix_IndexValues(B), nnz * sizeof(sunindextype)) == 0 &&
         std::memcmp(SUNSparseMatrix_Data(A), SUNSparseMatrix_Data(B), nnz * sizeof(double)) == 0;
}
}  // namespace

TEST_CASE("fluid: the compiled sparse-matrix operations give the library's bits, and hand back what they do not cover") {
  Context c;
  std::mt19937 rng(12);
  for (bool diagonal : {true, false}) {
    CAPTURE(diagonal);
    SUNMatrix A = random_csc(c.ctx, 9, diagonal, rng, 4);
    SUNMatrix lib = twin(A, false), ours = twin(A, true);
    REQUIRE(same_bits(lib, ours));
    // A = c A + I (a missing diagonal: the library inserts it; the compiled form hands it over)
    CHECK(SUNMatScaleAddI(-0.731, lib) == 0);
    CHECK(SUNMatScaleAddI(-0.731, ours) == 0);
    CHECK(same_bits(lib, ours));
    // copy back into a matrix with spare capacity, then into a clone (which keeps the operations)
    CHECK(SUNMatCopy(A, lib) == 0);
    CHECK(SUNMatCopy(A, ours) == 0);
    CHECK(same_bits(lib, ours));
    SUNMatrix lib2 = SUNMatClone(lib), ours2 = SUNMatClone(ours);
    CHECK(static_cast<bool>(ours2->ops->copy == ours->ops->copy));
    CHECK(SUNMatCopy(lib, lib2) == 0);
    CHECK(SUNMatCopy(ours, ours2) == 0);
    CHECK(same_bits(lib2, ours2));
    CHECK(SUNMatZero(lib) == 0);
    CHECK(SUNMatZero(ours) == 0);
    CHECK(same_bits(lib, ours));
    for (SUNMatrix M : {A, lib, ours, lib2, ours2}) SUNMatDestroy(M);
  }
}
