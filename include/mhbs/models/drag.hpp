// Fluid-particle drag closures (model.md §4.4).
// beta [kg/(m^3 s)] is the interphase momentum coefficient per unit mixture volume:
// force density on the fluid -beta (U - v); force on particle i beta V_p (U - v_i)/(1 - n).
#pragma once
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "mhbs/core/registry.hpp"

namespace mhbs::models {

/// Drag coefficient of a sphere, Schiller-Naumann form of [M] eq. 16:
/// C_D = 24/Re (1 + 0.15 Re^0.687) for Re < 1000, 0.44 otherwise.
double drag_coefficient(double Re);
/// C_D * Re, finite at Re -> 0 (24 in the Stokes limit).
double drag_coefficient_times_re(double Re);

/// Ergun (model.md §4.4, n < 0.8): 150 (1-n)^2 mu/(n d^2) + 1.75 (1-n) rho |du|/d.
double beta_ergun(double n, double d, double rho_f, double mu, double slip);
/// Wen-Yu (n >= 0.8): 0.75 C_D Re mu (1-n) n^-2.65 / d^2, Re = n rho d |du| / mu.
double beta_wen_yu(double n, double d, double rho_f, double mu, double slip);
/// Wen-Yu drag on one grain per unit of its volume and of the slip, beta / (1 - n)
/// [kg/(m^3 s)] = 0.75 C_D Re mu n^-2.65 / d^2: finite at n = 1 (a single grain in still water).
double wen_yu_grain_coefficient(double n, double d, double rho_f, double mu, double slip);
/// Gidaspow: Ergun below n = 0.8, Wen-Yu above ([M] eq. 14-16).
double beta_gidaspow(double n, double d, double rho_f, double mu, double slip);

/// A drag law selectable by name (`coupling.drag.type`).
class DragLaw {
 public:
  virtual ~DragLaw() = default;
  /// n: porosity seen by the closure; d: particle diameter [m]; slip: |U - v| [m/s].
  virtual double beta(double n, double d, double rho_f, double mu, double slip) const = 0;
  /// out[k] = beta(n[k], d[k], rho_f[k], mu, slip[k]) for k < m: one call per coupling
  /// interval, so the closure's divisions for successive grains overlap (same values).
  virtual void beta_all(size_t m, const double* n, const double* d, const double* rho_f, double mu,
                        const double* slip, double* out) const;
  virtual std::string name() const = 0;
};

/// `coupling.drag.type`: "gidaspow" (default), "ergun", "wen_yu".
const Registry<std::unique_ptr<DragLaw>>& drag_laws();

}  // namespace mhbs::models
