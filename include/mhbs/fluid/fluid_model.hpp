// Semi-discrete locally averaged Navier-Stokes equations for the pore water
// (model.md §4.1, "Model A"), finite volumes on the staggered grid of grid.hpp:
//   d(m)/dt  + div(J) = 0,                           m = n rho_f,  J = n rho_f U
//   d(J)/dt  + div(J U) = -n grad P - beta (U - v_s) + n mu lap U + m g
// with P = P_Tait(m/n). The particle fields (n, v_s, d) come from the DEM and are frozen over
// a coupling interval, except n, which ramps linearly from its value at the interval start
// to the predicted value at its end, so pore-volume changes never enter as a jump. With a
// coupler the faces' n and m come from the grains (SolidFields::drag_c, face_solid): the
// fluid's drag and -n grad P are exactly the reaction of the grains' drag and -V_p grad P.
//
// The ODE state is y = [m - m_ref | J_x | J_y]: storing m relative to a constant reference
// keeps CVODE's relative error test from swamping the pressure (1e-6 of m is 2 kPa of P).
//
// fluid.model = "darcy" (FluidParams::darcy) drops the momentum balance's inertia, advection
// and viscosity: each face's U follows from the quasi-static balance of pressure, gravity and
// the grains' drag, 0 = -n_f grad P + m_f g - (C_f U - D_f) / V_f, so the state is y = [m - m_ref]
// and the cells' compressibility with this Darcy exchange is all that is left (no pressure
// waves). It needs the grains' drag on every face with an equation (C_f > 0).
#pragma once
#include <array>
#include <vector>

#include "mhbs/fluid/grid.hpp"
#include "mhbs/fluid/sparse.hpp"
#include "mhbs/models/tait.hpp"

namespace mhbs::fluid {

struct FluidParams {
  double viscosity = 1e-3;                ///< mu [Pa s]
  std::array<double, 2> gravity{0, 0};    ///< g [m/s^2]
  bool advection = true;                  ///< include div(J U) (first-order upwind)
  double porosity_floor = 0.05;           ///< n used by the fluid is at least this
  bool track_outflow = false;             ///< one more unknown: mass out through pressure faces [kg]
  bool darcy = false;                     ///< fluid.model = "darcy": quasi-static face momentum (above)
};

/// Particle-derived cell fields (set by the coupler).
struct SolidFields {
  std::vector<double> n_start, n_end;  ///< porosity at t_start and t_end (2D area fraction)
  double t_start = 0.0, t_end = 0.0;
  std::vector<double> vx, vy;          ///< volume-weighted mean particle velocity [m/s]
  std::vector<double> diameter;        ///< volume-weighted mean particle diameter [m]
  /// Drag exchange per face direction (0: x-faces, 1: y-faces), built by the coupler from the
  /// grains and frozen over the interval: the fluid's drag sink on face f is
  /// -(drag_c[f] U_f - drag_d[f]) / V_f with drag_c = sum_i w_if c_i [kg/s] and
  /// drag_d = sum_i w_if c_i v_i [N] over the grains i (c_i = beta_i V_i / (1 - n_i), w_if the
  /// weights that interpolate U_f to grain i), so it is exactly minus the grains' drag.
  /// Empty: no drag.
  std::array<std::vector<double>, 2> drag_c, drag_d;
  /// Solid volume per face [m^3], gathered from the grains with the weights that interpolate
  /// the face pressure gradients to them (frozen over the interval): the face porosity is
  /// n_f = 1 - face_solid / V_f, so -n_f grad P is -grad P plus the reaction of the grains'
  /// -V_p grad P (model.md §4.1, F^f; §4.5), exactly. Empty: n_f is the mean of its cells' n.
  std::array<std::vector<double>, 2> face_solid;
  void resize(int nc);
};

/// Accumulated work counters of the RHS (reported in the solver statistics).
struct RhsCounters {
  long evals = 0;
  long recoverable_failures = 0;
};

/// Thrown inside the RHS for a state that a smaller step may cure (negative density, NaN).
struct RecoverableRhsError {
  const char* what = "";
  long index = -1;  ///< unknown or cell concerned
};

/// The moving box of an undrained test: the grid stretches affinely with the walls.
struct GridBox {
  double x0 = 0, y0 = 0, lx = 1, ly = 1;
};

class FluidModel {
 public:
  FluidModel(const Grid& grid, const std::array<Boundary, 4>& bc, const models::TaitEos& eos,
             const FluidParams& params);

  /// Geometry at the time of the last evaluation (moving grids) or the fixed grid.
  const Grid& grid() const { return grid_; }
  /// The grid geometry at time t (moving grids interpolate the box linearly in time).
  Grid grid_at(double t) const;
  /// Move the box from b0 at t0 to b1 at t1 (ALE: the state holds the fluid mass per
  /// *reference* cell volume and the face fluxes relative to the grid, so mass is conserved
  /// exactly and no flux crosses a moving wall).
  void set_motion(const GridBox& b0, double t0, const GridBox& b1, double t1);
  bool moving() const { return motion_; }
  struct Motion { GridBox b0, b1; double t0, t1; };
  Motion motion() const { return {box0_, box1_, mt0_, mt1_}; }
  const models::TaitEos& eos() const { return eos_; }
  const FluidParams& params() const { return params_; }
  /// fluid.model: "navier_stokes" or "darcy".
  const char* model_name() const { return params_.darcy ? "darcy" : "navier_stokes"; }
  const std::array<Boundary, 4>& boundaries() const { return bc_; }
  SolidFields& solid() { return solid_; }
  const SolidFields& solid() const { return solid_; }

  size_t size() const { return offset_outflow() + (params_.track_outflow ? 1 : 0); }
  /// Index of the cumulative outflow [kg] (track_outflow only).
  size_t offset_outflow() const { return static_cast<size_t>(params_.darcy ? nc_ : nc_ + nfx_ + nfy_); }
  int ncells() const { return nc_; }
  /// Where J_x and J_y start in the state (navier_stokes only: the Darcy state is the cells').
  size_t offset_fx() const { return static_cast<size_t>(nc_); }
  size_t offset_fy() const { return static_cast<size_t>(nc_ + nfx_); }

  /// Discrete hydrostatic equilibrium at rest for the current porosity, with absolute
  /// pressure P_top at the top face (y = y0 + ly). Sets m_ref and returns the state y.
  std::vector<double> hydrostatic_state(double P_top);
  const std::vector<double>& m_ref() const { return m_ref_; }
  void set_m_ref(std::vector<double> m) { m_ref_ = std::move(m); }

  /// Which terms rhs() evaluates: all of them, all but the momentum advection (the stiff
  /// part: pressure, compressibility, drag, viscosity) or the advection alone (ARKODE IMEX).
  enum class Terms { All, Stiff, Advection };
  /// f(t, y). Not thread-safe (scratch arrays). Throws RecoverableRhsError.
  void rhs(double t, const double* y, double* ydot, Terms terms = Terms::All) const;

  /// Jacobian sparsity: continuity rows see their 4 faces; momentum rows a 7x5 window.
  /// `compact` keeps only the stiff couplings (pressure-velocity, drag and viscosity along
  /// the face's own direction), a subset of the full pattern with a third of its LU fill.
  CscPattern jacobian_pattern(bool compact = false) const;
  /// Typical magnitude of each unknown (finite-difference step scale).
  std::vector<double> typical_scale() const;
  /// Absolute tolerance per unknown from pressure [Pa] and velocity [m/s] tolerances.
  std::vector<double> absolute_tolerances(double atol_P, double atol_U) const;

  /// Fill the derived fields below from state y at time t.
  void evaluate(double t, const double* y);
  // Derived fields after evaluate():
  std::vector<double> P, rho, n;   ///< per cell [Pa], [kg/m^3], [-]
  std::vector<double> ucx, ucy;    ///< cell-centre fluid velocity [m/s]
  std::vector<double> ufx, ufy;    ///< face velocities [m/s]
  std::vector<double> gpx, gpy;    ///< pressure gradient at faces [Pa/m]
  /// Porosity n_f of the D-faces (0: x, 1: y) the momentum balance uses.
  const std::vector<double>& face_porosity(int D) const { return nf_[static_cast<size_t>(D)]; }
  /// Mass flux J of the D-faces relative to the grid [kg/(m^2 s)] (0 at walls), either model.
  const std::vector<double>& face_mass_flux(int D) const { return jf_[static_cast<size_t>(D)]; }
  /// Total fluid mass in the grid [kg] (sum of m V_cell).
  double fluid_mass(const double* y) const;
  /// Mass flux out through the Pressure boundaries [kg/s] at the last rhs() or evaluate():
  /// a pressure face's J is its unknown (navier_stokes) or its Darcy flux.
  double boundary_outflow() const;

  /// A uniform drag beta [kg/(m^3 s)] on every face against solid at rest (tests, drained
  /// columns without a coupler): drag_c = beta V_f, drag_d = 0.
  void set_uniform_drag(double beta);
  /// Control volume of D-face (a, b) in local axes at the current geometry [m^3].
  double face_volume(int D, int a) const;

  /// Porosity of cell c at time t (ramped, floored).
  double porosity(int c, double t) const;
  mutable RhsCounters counters;

 private:
  template <int D>
  void momentum_rhs(double* dJ, Terms terms) const;
  template <int D>
  double advection(int a, int b) const;
  void face_fields(double t, const double* y) const;
  double face_pressure_gradient(int D, int a, int b) const;
  // fluid.model = "darcy": the face velocity of the quasi-static balance, from the cells' P.
  double darcy_velocity(int D, int a, size_t f, double gradP, double mf, double nf, double ug) const;

  void set_geometry(double t) const;
  mutable Grid grid_;  // current geometry
  Grid ref_;           // geometry at construction (reference cell volume)
  bool motion_ = false;
  GridBox box0_, box1_;
  double mt0_ = 0, mt1_ = 0;
  mutable double gvx0_ = 0, gvlx_ = 0, gvy0_ = 0, gvly_ = 0;  // grid velocity: U_g = v0 + xi * vL
  std::array<Boundary, 4> bc_;
  models::TaitEos eos_;
  FluidParams params_;
  SolidFields solid_;
  int nc_, nfx_, nfy_;
  std::vector<double> m_ref_;
  // scratch, filled by face_fields()
  mutable std::vector<double> m_, n_, P_, s_;        // cells: mass, porosity, pressure, solid fraction
  mutable std::vector<double> ucx_, ucy_;            // cells: centre velocity
  mutable std::array<std::vector<double>, 2> mf_, nf_, uf_, jf_;  // faces by direction
};

}  // namespace mhbs::fluid
