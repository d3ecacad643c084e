// Methane-hydrate properties and MH bond formulas (model.md §2-§3, [M] eq. 7-12 corrected).
// All pure functions of scalars in SI units unless stated.
#pragma once
#include <cmath>
#include <string>
#include <vector>

namespace mhbs::models {

/// Pure-MH strength and stiffness fits (model.md §2, [M] eq. 8, 10), p_a = 0.1 MPa:
///   q_t/p_a = 0.45 p_c/p_a - 1.15 T/T0 + 101.75 rho/rho_w - 74.39
///   q_c/p_a = 0.81 p_c/p_a - 2.08 T/T0 + 184.16 rho/rho_w - 134.65
///   E/p_a   = 3.00 p_c/p_a - 1.98 T/T0 + 4950.50 rho/rho_w - 1821.78
/// T/T0 is the Celsius temperature (T0 = 1 degC) unless `kelvin_ratio` (T/274.15 K, the
/// reading that reproduces [M]'s 11.45 MPa).
struct HydrateProps {
  double q_t = 0, q_c = 0, E = 0;      ///< [Pa], clamped at >= 0
  std::vector<std::string> warnings;   ///< validity range, clamping
};
HydrateProps hydrate_properties(double p_c_Pa, double T_K, double rho_ratio, bool kelvin_ratio = false);

/// MH area between two disks within |y| <= B/2 (model.md §3.1), B in (0, 2 Rbar]:
///   A_b = h_min B + 2 Rbar B - B sqrt(Rbar^2 - B^2/4) - 2 Rbar^2 asin(B / (2 Rbar))
double bond_area(double B, double h_min, double Rbar);

/// The bond stiffness rule of model.md §3.5: "2Et" (the PFC2D convention, K_n^b = 2 E t, which
/// does not depend on the width) or "EBt/h" (a column of area B t and mean thickness A_b/B).
enum class BondStiffnessRule { TwoEt, EBtOverH };

/// One bond's strengths, stiffnesses and moment arm from its width B [m], its thickness at the
/// centre line h_min [m], the grains' common radius Rbar [m], the disks' thickness t [m] and the
/// hydrate's properties at the bond's (P, T): R_tb = q_t B t, R_cb = q_c B t ([M] eq. 7c,d),
/// K_n^b by the rule, K_s^b = (2/3) K_n^b, K_r^b = K_n^b B^2/12 (model.md §3.2, §3.5). The width
/// is also the arm of R_r and of the rolling dashpot. Used at activation and while the hydrate
/// dissociates (the width shrinks), so the bond is one consistent object.
struct BondParams {
  double B = 0, Rtb = 0, Rcb = 0, kn = 0, ks = 0, kr = 0;
};
/// K_s^b / K_n^b (model.md §3.5).
constexpr double kBondShearToNormal = 2.0 / 3.0;
BondParams bond_params(double B, double h_min, double Rbar, double thickness, const HydrateProps& hp,
                       BondStiffnessRule rule);

/// The dissociation rate of a bond's width fraction f = B/B0 [1/s] (model.md §9): outside the
/// stability field (P < P_eq) d f/d t = -(P_eq - P)/(P_eq tau_d), linear in the undersaturation;
/// 0 inside it. tau_d [s] > 0.
double dissociation_rate(double P_Pa, double P_eq_Pa, double tau_d_s);

/// Fitting functions of h_min [m] (model.md §3.3), dimensionless.
double bond_fs(double h_min);
double bond_fr(double h_min);
inline double bond_kappa_s(double h) { return 0.41 - 61.07 * h; }
inline double bond_kappa_r(double h) { return 0.83 - 146.36 * h; }

enum class EnvelopeReading { A, B };
/// Shear and rolling strengths of a bond at total normal force F_n (compression positive),
/// model.md §3.4. `length` is the moment arm of R_r (the bond width B). Zero outside
/// (-R_tb, R_cb).
struct BondEnvelope {
  double Rs = 0;  ///< [N]
  double Rr = 0;  ///< [N m]
};
BondEnvelope bond_envelope(double Fn, double Rtb, double Rcb, double h_min, double length,
                           EnvelopeReading reading);

/// Dissociated: the hydrate left the stability field and the bond lost its width (scene dissociation).
enum class BondFailure { None = 0, Tension = 1, Compression = 2, Shear = 3, Dissociated = 4 };
/// The shear/rolling part of the failure test for -R_tb < F_n < R_cb: the full envelope.
BondFailure bond_failure_by_envelope(double Fn, double Fs, double M, double Rtb, double Rcb, double h_min,
                                     double length, EnvelopeReading reading);
/// The screens' common test: intact if (F_s, M) lies inside the envelope whose strengths are
/// bounded below by fs κ_s x pl and fr κ_r length x pl (pl a lower bound of ln(L/x)^0.59).
inline bool bond_inside_lower_bounds(double Fs, double M, double x, double ks, double kr, double length, double pl,
                                     double fs, double fr) {
  if (!(ks > 0 && kr > 0 && pl > 0)) return false;
  const double a = Fs / (fs * ks * x * pl), b = M / (fr * kr * length * x * pl);
  return a * a + b * b < 1.0 - 1e-9;
}
/// The screen of bond_failure: true only for a bond that is intact by lower bounds of R_s and
/// R_r, so it cannot change the answer; false: run the full test. ln y >= 2(y-1)/(y+1) = lgl for
/// y = L/x > 1, and f_s >= 1.16, f_r >= 1.13. Reading A (R = f κ x l^0.59): l^0.59 >=
/// min(l, sqrt(l)). Reading B (R = f x l^κ, κ_s, κ_r in (0, 1] for h_min below 5.7 mm):
/// l^κ >= min(l, 1). For -R_tb < F_n < R_cb (bond_failure has decided tension and crushing before).
inline bool bond_surely_intact(double Fn, double Fs, double M, double Rtb, double Rcb, double h, double length,
                               EnvelopeReading reading) {
  const double x = Fn + Rtb, L = Rcb + Rtb;
  const double lgl = 2.0 * (L - x) / (L + x);
  if (reading == EnvelopeReading::A) {
    const double pl = lgl >= 1.0 ? std::sqrt(lgl) : lgl;
    return bond_inside_lower_bounds(Fs, M, x, bond_kappa_s(h), bond_kappa_r(h), length, pl, 1.16, 1.13);
  }
  const double ks = bond_kappa_s(h), kr = bond_kappa_r(h);
  if (!(ks > 0 && ks <= 1 && kr > 0 && kr <= 1)) return false;
  return bond_inside_lower_bounds(Fs, M, x, 1.0, 1.0, length, lgl >= 1.0 ? 1.0 : lgl, 1.16, 1.13);
}
/// The second screen, for the bonds the first leaves (mostly compressed ones, ln(L/x) < 1, where
/// the first screen's l^p >= l is loose): tighter lower bounds of R_s and R_r at the cost of
/// square roots and a division, f_s, f_r from exp(-z^2) <= 1/(1+z^2). Reading A: l^0.59 >= l^0.75
/// for l <= 1 (and >= l^0.5 above). Reading B: l^κ_s >= min(l^0.5, 1) (κ_s <= 0.41) and l^κ_r >=
/// min(l^0.875, 1) (κ_r <= 0.83). Still lower bounds, so it cannot change the answer.
inline bool bond_intact_by_tighter_bounds(double Fn, double Fs, double M, double Rtb, double Rcb, double h,
                                          double length, EnvelopeReading reading) {
  const double x = Fn + Rtb, L = Rcb + Rtb;
  const double lgl = 2.0 * (L - x) / (L + x);  // <= ln(L/x)
  const double r = std::sqrt(lgl);
  const double z = 1000 * h - 1.15, e = 1.0 / (1.0 + z * z);  // model.md §3.3: f = 2.05 - c exp(-z^2)
  if (reading == EnvelopeReading::A) {
    const double pl = lgl >= 1.0 ? r : r * std::sqrt(r);
    return bond_inside_lower_bounds(Fs, M, x, bond_kappa_s(h), bond_kappa_r(h), length, pl, 2.05 - 0.89 * e,
                                    2.05 - 0.92 * e);
  }
  const double ks = bond_kappa_s(h), kr = bond_kappa_r(h);
  if (!(ks > 0 && ks <= 0.5 && kr > 0 && kr <= 0.875 && lgl > 0)) return false;
  const double r2 = std::sqrt(r);
  const double pls = lgl >= 1.0 ? 1.0 : r, plr = lgl >= 1.0 ? 1.0 : r * r2 * std::sqrt(r2);  // l^(1/2 + 1/4 + 1/8)
  const double a = Fs / ((2.05 - 0.89 * e) * x * pls), b = M / ((2.05 - 0.92 * e) * length * x * plr);
  return a * a + b * b < 1.0 - 1e-9;
}
/// Failure test of model.md §3.6 (the corrected [M] eq. 12); inline for the DEM's
/// every-step test: most bonds end at the screens, without the pow and log of the envelope.
inline BondFailure bond_failure(double Fn, double Fs, double M, double Rtb, double Rcb, double h_min, double length,
                                EnvelopeReading reading) {
  if (Fn <= -Rtb) return BondFailure::Tension;
  if (Fn >= Rcb) return BondFailure::Compression;
  if (bond_surely_intact(Fn, Fs, M, Rtb, Rcb, h_min, length, reading)) return BondFailure::None;
  if (bond_intact_by_tighter_bounds(Fn, Fs, M, Rtb, Rcb, h_min, length, reading)) return BondFailure::None;
  return bond_failure_by_envelope(Fn, Fs, M, Rtb, Rcb, h_min, length, reading);
}
const char* bond_failure_name(BondFailure f);
/// [M]'s two-way label of a broken bond (model.md §3.6, [M] Fig. 11): tension (black) or
/// compression (red); a shear/rolling failure is labelled by the sign of its F_n.
enum class ManuscriptLabel { Tension = 1, Compression = 2 };
ManuscriptLabel manuscript_label(BondFailure mode, double Fn);

}  // namespace mhbs::models
