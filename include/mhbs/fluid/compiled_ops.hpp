// Compiled serial N_Vector and CSC sparse-matrix operations for SUNDIALS.
//
// Debian 12's SUNDIALS 6.4.1 is built without optimization (-O0: every loop keeps its sum and
// index on the stack), so on the CU test's 165-unknown fluid CVODE's own vector arithmetic cost
// more than the fluid model's right-hand side. These replace the operations CVODE and ARKODE call
// on every step with the same arithmetic, element by element and in the same order (reductions
// stay sequential, no fused multiply-add), so the results are the same bits
// (tests/unit/test_compiled_ops.cpp compares each against the library's own).
#pragma once
#include <sundials/sundials_matrix.h>
#include <sundials/sundials_nvector.h>

namespace mhbs::fluid {

/// Replace a serial vector's arithmetic operations; vectors cloned from it (all of CVODE's and
/// ARKODE's work vectors) inherit them.
void use_compiled_vector_ops(N_Vector v);
/// Replace a CSC sparse matrix's zero, copy and scale-add-identity (and clone, so the
/// integrator's saved Jacobian has them too). A case the compiled form does not cover (a missing
/// diagonal, too little storage, other shapes) is handed to the library's own.
void use_compiled_sparse_ops(SUNMatrix A);

/// Whether a vector's (a matrix's) operations are the compiled ones: every one replaced above.
bool has_compiled_vector_ops(N_Vector v);
bool has_compiled_sparse_ops(SUNMatrix A);

}  // namespace mhbs::fluid
