// Time integration of the semi-discrete fluid through SUNDIALS (selectable by
// `fluid.integrator.type`): CVODE BDF (default), ARKODE implicit DIRK, or ARKODE IMEX
// (advection explicit), all with a KLU sparse direct solver on a coloured finite-difference
// Jacobian of the implicit part.
#pragma once
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mhbs/core/registry.hpp"
#include "mhbs/fluid/fluid_model.hpp"

namespace mhbs::fluid {

struct IntegratorSettings {
  std::string type = "cvode_bdf";  ///< "cvode_bdf" | "arkode_dirk" | "arkode_imex" | "arkode_trbdf2_interval"
  double rtol = 1e-6;              ///< relative tolerance
  double atol_pressure = 1.0;      ///< [Pa] absolute tolerance on cell pressure
  double atol_velocity = 1e-6;     ///< [m/s] absolute tolerance on face velocity
  int max_order = 2;               ///< BDF order limit: 1-2 are A-stable for undamped acoustic modes
  long max_steps = 200000;         ///< internal steps allowed per coupling interval
  long lsetup_frequency = 20;      ///< steps between linear-solver setups (KLU refactor)
  long jacobian_frequency = 51;    ///< steps between Jacobian evaluations
  int max_nonlinear_iterations = 3;  ///< Newton iterations per implicit solve (SUNDIALS' default 3)
  bool compact_jacobian = true;    ///< factor only the stiff couplings (see jacobian_pattern)
  bool compiled_ops = true;        ///< our compiled vector and sparse-matrix operations (same bits); false: the library's
};

struct IntegratorStats {
  long steps = 0, rhs_evals = 0, rhs_evals_jacobian = 0, jacobian_evals = 0;
  long nonlinear_iterations = 0, nonlinear_failures = 0, error_test_failures = 0;
  long linear_setups = 0, recoverable_rhs_failures = 0;
  long fallback_intervals = 0;  ///< arkode_trbdf2_interval: intervals redone with adaptive steps
  int jacobian_colors = 0;
  long jacobian_nnz = 0;
  long lu_nnz = 0;  ///< nonzeros of the KLU factors (fill)
  double last_step_s = 0.0;
  /// Add the counts of a later integrator (after a restart); the pattern sizes, the last step
  /// and the recoverable-failure count (kept by the model over its life) are taken from it.
  IntegratorStats& operator+=(const IntegratorStats& o) {
    for (auto [dst, src] : {std::pair{&steps, o.steps}, {&rhs_evals, o.rhs_evals}, {&rhs_evals_jacobian, o.rhs_evals_jacobian},
                            {&jacobian_evals, o.jacobian_evals}, {&nonlinear_iterations, o.nonlinear_iterations},
                            {&nonlinear_failures, o.nonlinear_failures}, {&error_test_failures, o.error_test_failures},
                            {&linear_setups, o.linear_setups}, {&fallback_intervals, o.fallback_intervals}})
      *dst += src;
    jacobian_colors = o.jacobian_colors;
    jacobian_nnz = o.jacobian_nnz;
    lu_nnz = o.lu_nnz;
    last_step_s = o.last_step_s;
    recoverable_rhs_failures = o.recoverable_rhs_failures;
    return *this;
  }
};

class FluidIntegrator {
 public:
  virtual ~FluidIntegrator() = default;
  /// Integrate to exactly t_out (stop time; never past a coupling time).
  virtual void advance(double t_out) = 0;
  /// Restart from state y at time t (after a checkpoint load or an external change).
  virtual void reset(double t, const std::vector<double>& y) = 0;
  virtual const double* state() const = 0;
  virtual double time() const = 0;
  virtual IntegratorStats stats() const = 0;
  virtual std::string name() const = 0;
  /// Whether its state vector (and the Jacobian, if it has one) run the compiled operations of
  /// compiled_ops.hpp; every work vector is cloned from the state vector.
  virtual bool compiled_ops_installed() const = 0;
};

/// `fluid.integrator.type`: "cvode_bdf" (default) | "arkode_dirk" | "arkode_imex" |
/// "arkode_trbdf2_interval" (one fixed TR-BDF2 step per coupling interval).
using IntegratorRegistry = Registry<std::unique_ptr<FluidIntegrator>, const IntegratorSettings&, FluidModel&,
                                    double, const std::vector<double>&>;
const IntegratorRegistry& fluid_integrators();
/// The integrator of s.type from state y0 at time t0.
std::unique_ptr<FluidIntegrator> make_fluid_integrator(const IntegratorSettings& s, FluidModel& model, double t0,
                                                       const std::vector<double>& y0);

}  // namespace mhbs::fluid
