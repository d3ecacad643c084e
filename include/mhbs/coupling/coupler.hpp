// The operator-split CFD-DEM loop of design.md §3 (Model A of model.md §4.1):
//   1. map DEM -> grid: porosity (ramped to the positions predicted at the interval end),
//      mean particle velocity and diameter per cell;
//   2. advance the fluid over the interval with SUNDIALS, stop time at the interval end;
//   3. interpolate U, grad P, n, rho_f to each particle;
//   4. run dem_substeps DEM steps; each computes the drag with the particle's current
//      velocity:  f_i = c_i (U(x_i) - v_i)  -  V_p grad P   (buoyancy is in grad P),
//      c_i = beta_i V_p / (1 - n_i) frozen over the interval.
// The drag exchange is equal and opposite (design.md §3): before the fluid step the grains'
// c_i are gathered onto the faces with the weights that interpolate U to them, and the fluid
// takes -(C_f U_f - D_f) (SolidFields::drag_c, drag_d), exactly minus the grains' drag at the
// interval's state; the imbalance is measured every interval.
#pragma once
#include <array>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "mhbs/core/log.hpp"
#include "mhbs/coupling/void_fraction.hpp"
#include "mhbs/dem/system.hpp"
#include "mhbs/fluid/fluid_model.hpp"
#include "mhbs/fluid/integrator.hpp"
#include "mhbs/models/drag.hpp"

namespace mhbs::coupling {

struct CouplingSettings {
  int dem_substeps = 50;            ///< DEM steps per fluid step
  double auto_stability = 0.5;      ///< dem_substeps = 0: largest interval with omega_f dt_f below this
  bool xu_yu = false;               ///< porosity_conversion = "xu_yu"
  bool predict_porosity = true;     ///< ramp n towards x + v dt_f (no jumps in pore volume)
  double smoothing_radius = 0.0;    ///< [m] porosity deposition radius (0 = exact overlap)
  bool cic = false;                 ///< void_fraction = "cic": cloud-in-cell + consistent pressure force
};

/// Wall-clock split of a coupled run [s].
struct CouplingTimers {
  Stopwatch dem, fluid, coupling;
};

namespace detail {
// The bilinear blend of four node values (weights wx of i1, wy of j1), in one fixed order:
// every interpolation of the coupling uses it, so a vector loop gives the scalar loop's bits.
inline double bilinear(double wx, double wy, double f00, double f10, double f01, double f11) {
  return (1 - wx) * (1 - wy) * f00 + wx * (1 - wy) * f10 + (1 - wx) * wy * f01 + wx * wy * f11;
}
// Bilinear weights on a lattice of nodes (i0..i1 x j0..j1, weights of i1 and j1), clamped.
struct Lattice {
  int i0, i1, j0, j1;
  double wx, wy;
  template <class F, class Index>
  double operator()(const F& f, Index idx) const {
    return bilinear(wx, wy, f[idx(i0, j0)], f[idx(i1, j0)], f[idx(i0, j1)], f[idx(i1, j1)]);
  }
};
// Every grain's bracketing node k0 and the weight w of node k0 + 1 on one lattice axis
// (clamped at the ends), in arrays: the x-face, y-face and cell lattices share four axes.
struct Axis {
  std::vector<int> k0;
  std::vector<double> w;
};
struct GrainAxes {
  Axis xf, xc, yf, yc;                    // x on the faces (x0 + i dx) and centres, y likewise
  std::vector<int> free_x, free_y;  // between the first and last cell centres (cloud-in-cell)
  size_t size() const { return xf.k0.size(); }
};
}  // namespace detail

class Coupler final : public dem::ForceField {
 public:
  Coupler(fluid::FluidModel& model, dem::DemSystem& dem, const models::DragLaw& drag,
          const CouplingSettings& s);

  /// Map the particles at the current time (no prediction): porosity at t0. warn = false for a
  /// restart, whose grid is still the reference one until the checkpoint restores its motion.
  void initialize_solid(bool warn = true);
  /// The fluid grid follows the DEM box walls (undrained tests; needs dem.box).
  void follow_walls() { follow_walls_ = true; }
  /// Create the fluid integrator from state y0 at time t0.
  void start_fluid(const fluid::IntegratorSettings& is, double t0, const std::vector<double>& y0);

  /// One coupling interval: steps 1-4 above. Advances the DEM by dem_substeps steps.
  void step();

  double fluid_dt() const { return dem_.dt * settings_.dem_substeps; }
  void set_substeps(int n) { settings_.dem_substeps = n; }
  fluid::FluidIntegrator& integrator() { return *integ_; }
  const CellMap& cells() const { return cells_; }
  CouplingTimers timers;
  /// Per-particle fluid quantities frozen over the current interval.
  struct ParticleFluid {
    std::vector<double> ux, uy, gpx, gpy, n, rho;
  } at;
  /// Fluid force on particle i split into drag and pressure-gradient parts [N].
  std::vector<double> drag_x, drag_y, pgrad_x, pgrad_y;
  /// Pore-pressure forces on boundary ("membrane") grains, [M] eq. 28, frozen over the
  /// interval like the fields above and added to the fluid force [N]; empty: none.
  std::vector<double> boundary_fx, boundary_fy;
  /// Called whenever the fluid fields at the particles are refreshed (start, every interval),
  /// before the DEM substeps: the place to set boundary_fx/fy from the new pressures.
  std::function<void()> on_fluid_update;

  /// Start-up report of the CFD-DEM rules of thumb (logged; warnings when broken).
  void report_rules_of_thumb() const;
  /// Estimated angular frequency of a grain on the pore-water "spring" [rad/s].
  double grain_fluid_frequency() const;
  /// Cell void fractions (after initialize_solid / step), before the fluid's floor.
  const std::vector<double>& cell_porosity() const { return cells_.porosity; }
  /// |sum of the grains' drag + sum of the fluid's drag reaction| over sum |grain drag|,
  /// accumulated over the intervals so far at each interval's state (round-off: ~1e-16).
  double exchange_imbalance_rel() const { return exch_abs_ > 0 ? exch_diff_ / exch_abs_ : 0.0; }
  /// |sum_i V_p grad P(x_i) - sum_f (1 - n_f) V_f grad P_f| over sum_i V_p |grad P(x_i)|, the
  /// same way: the grains' pressure force against the solid share of the fluid's -n grad P.
  double pressure_imbalance_rel() const { return pres_abs_ > 0 ? pres_diff_ / pres_abs_ : 0.0; }
  /// The accumulated sums behind both (checkpoints): |imbalance| and sum |grain drag| [N],
  /// then the same for the pressure force.
  std::array<double, 4> exchange_sums() const { return {exch_diff_, exch_abs_, pres_diff_, pres_abs_}; }
  void set_exchange_sums(const std::array<double, 4>& s) {
    exch_diff_ = s[0]; exch_abs_ = s[1]; pres_diff_ = s[2]; pres_abs_ = s[3];
  }
  /// The drag impulse actually exchanged, summed over the intervals: the grains' c_i (U_i(t1) -
  /// v_i) over the DEM substeps, weighted as the velocity-Verlet kicks apply them (h, dt, ...,
  /// dt, h), against the fluid's -(C_f U_f - D_f) over its step, U_f by the trapezoid of its
  /// values at t0 and t1, on the faces with a momentum equation; a wall face's share is the
  /// wall's (impulse_wall_share_rel). |grains + fluid + walls| over the larger side's sum of
  /// |impulse|. Not round-off: the grains see U(t1) and their own v(t), the fluid U(t) and
  /// v(t0), so it is bounded by impulse_imbalance_bound_rel().
  double impulse_imbalance_rel() const { return imp_abs_ > 0 ? imp_diff_ / imp_abs_ : 0.0; }
  /// sum_i c_i (dt_f |U_i(t1) - U_i(t0)|_1 / 2 + sum_k w_k |v_i(t_k) - v_i(t0)|_1), same
  /// denominator: the bound of the above (its terms are the velocities' change over the step).
  double impulse_imbalance_bound_rel() const { return imp_abs_ > 0 ? imp_bound_ / imp_abs_ : 0.0; }
  /// |the wall faces' share| over the same denominator.
  double impulse_wall_share_rel() const { return imp_abs_ > 0 ? imp_wall_ / imp_abs_ : 0.0; }
  /// The sums behind the three (checkpoints).
  std::array<double, 4> impulse_sums() const { return {imp_diff_, imp_abs_, imp_bound_, imp_wall_}; }
  void set_impulse_sums(const std::array<double, 4>& s) {
    imp_diff_ = s[0]; imp_abs_ = s[1]; imp_bound_ = s[2]; imp_wall_ = s[3];
  }
  /// The exchange checks above under their summary keys, in one place for every scene.
  std::array<std::pair<const char*, double>, 5> exchange_report() const {
    return {{{"momentum_exchange_imbalance_rel", exchange_imbalance_rel()},
             {"pressure_force_imbalance_rel", pressure_imbalance_rel()},
             {"momentum_exchange_impulse_imbalance_rel", impulse_imbalance_rel()},
             {"momentum_exchange_impulse_bound_rel", impulse_imbalance_bound_rel()},
             {"momentum_exchange_impulse_wall_share_rel", impulse_wall_share_rel()}}};
  }
  /// The drag coefficients c_i = beta_i V_p / (1 - n_i) [kg/s] of the current interval.
  const std::vector<double>& drag_coefficients() const { return coef_; }

  void add_forces(dem::Particles& p, double t) override;

 private:
  void interpolate_to_particles();
  void build_exchange(const fluid::Grid& g);
  void measure_exchange();
  void map(double dt_predict, const fluid::Grid& g);
  fluid::GridBox wall_box(double dt_ahead) const;
  bool follow_walls_ = false;
  fluid::FluidModel& model_;
  dem::DemSystem& dem_;
  const models::DragLaw& drag_;
  CouplingSettings settings_;
  std::unique_ptr<fluid::FluidIntegrator> integ_;
  CellMap cells_;
  bool floor_warned_ = false;
  std::vector<double> coef_;            // c_i of the interval [kg/s]
  std::vector<double> nd_, d_, slip_;   // build_exchange's per-grain drag inputs (scratch)
  std::vector<double> v0x_, v0y_;       // grain velocities the fluid's D_f was built with
  // The grains' lattice axes on lat_grid_, from build_exchange to the interpolation after the
  // fluid step (the grains have not moved in between): computed once per interval.
  void compute_axes(const fluid::Grid& g);
  detail::GrainAxes ax_;
  fluid::Grid lat_grid_;
  bool lat_valid_ = false;
  double exch_diff_ = 0, exch_abs_ = 0, pres_diff_ = 0, pres_abs_ = 0;
  // The impulse actually exchanged: per force evaluation of the substeps, the grains' drag sum
  // (x, y) and sum c |v - v0|_1; the fluid's face velocities at t0.
  void measure_impulse(double dtf);
  bool in_substeps_ = false;
  std::vector<std::array<double, 3>> calls_;
  std::vector<double> u0x_, u0y_;
  double exch_last_abs_ = 0;  // sum_i |c_i (U_i - v_i0)| of the interval [N]
  double imp_diff_ = 0, imp_abs_ = 0, imp_bound_ = 0, imp_wall_ = 0;
  bool imp_warned_ = false;
  bool pres_warned_ = false;
  void warn_porosity_floor();
};

}  // namespace mhbs::coupling
