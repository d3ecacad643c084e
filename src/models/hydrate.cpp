#include "mhbs/models/hydrate.hpp"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "mhbs/core/error.hpp"
#include "mhbs/models/contact.hpp"

namespace mhbs::models {

HydrateProps hydrate_properties(double p_c, double T_K, double rho_ratio, bool kelvin_ratio) {
  constexpr double pa = 0.1e6;  // [J2013c] p. 1017
  const double tC = T_K - 273.15;
  const double tr = kelvin_ratio ? T_K / 274.15 : tC;  // T/T0
  const double x = p_c / pa;
  HydrateProps h;
  h.q_t = pa * (0.45 * x - 1.15 * tr + 101.75 * rho_ratio - 74.39);
  h.q_c = pa * (0.81 * x - 2.08 * tr + 184.16 * rho_ratio - 134.65);
  h.E = pa * (3.00 * x - 1.98 * tr + 4950.50 * rho_ratio - 1821.78);
  if (tC < -30.0 || tC > 5.0)
    h.warnings.push_back(fmt::format("temperature {:.2f} degC is outside the fit's range (-30 to +5 degC): extrapolated", tC));
  if (p_c < 1.5e6 || p_c > 20e6)
    h.warnings.push_back(fmt::format("pore pressure {:.4g} MPa is outside the fit's range (1.5 to 20 MPa): extrapolated", p_c / 1e6));
  if (rho_ratio < 0.72 || rho_ratio > 0.84)
    h.warnings.push_back(fmt::format("hydrate density ratio {:.3f} is outside the fit's range (0.72 to 0.84): extrapolated", rho_ratio));
  for (auto [v, name] : {std::pair{&h.q_t, "q_t,max"}, {&h.q_c, "q_c,max"}, {&h.E, "E"}})
    if (*v < 0) {
      h.warnings.push_back(fmt::format("{} = {:.4g} Pa is negative at these conditions; clamped to 0", name, *v));
      *v = 0.0;
    }
  return h;
}

double bond_area(double B, double h, double R) {
  if (!(B > 0) || B > 2 * R * (1 + 1e-12)) throw Error("bond_area: need 0 < B <= 2 Rbar");
  B = std::min(B, 2 * R);
  return h * B + 2 * R * B - B * std::sqrt(std::max(0.0, R * R - 0.25 * B * B)) - 2 * R * R * std::asin(B / (2 * R));
}

double bond_fs(double h) { const double z = 1000 * h - 1.15; return 2.05 - 0.89 * std::exp(-z * z); }
double bond_fr(double h) { const double z = 1000 * h - 1.15; return 2.05 - 0.92 * std::exp(-z * z); }

BondEnvelope bond_envelope(double Fn, double Rtb, double Rcb, double h, double length, EnvelopeReading reading) {
  BondEnvelope e;
  const double x = Fn + Rtb, L = Rcb + Rtb;
  if (!(x > 0) || !(x < L)) return e;
  const double lg = std::log(L / x);
  if (reading == EnvelopeReading::A) {
    const double g = x * std::pow(lg, 0.59);
    e.Rs = bond_fs(h) * bond_kappa_s(h) * g;
    e.Rr = bond_fr(h) * bond_kappa_r(h) * length * g;
  } else {
    e.Rs = bond_fs(h) * x * std::pow(lg, bond_kappa_s(h));
    e.Rr = bond_fr(h) * length * x * std::pow(lg, bond_kappa_r(h));
  }
  return e;
}

BondFailure bond_failure_by_envelope(double Fn, double Fs, double M, double Rtb, double Rcb, double h, double length,
                                     EnvelopeReading reading) {
  const BondEnvelope e = bond_envelope(Fn, Rtb, Rcb, h, length, reading);
  if (!(e.Rs > 0) || !(e.Rr > 0)) return BondFailure::Shear;
  const double a = Fs / e.Rs, b = M / e.Rr;
  return a * a + b * b >= 1.0 ? BondFailure::Shear : BondFailure::None;
}

ManuscriptLabel manuscript_label(BondFailure mode, double Fn) {
  if (mode == BondFailure::Tension) return ManuscriptLabel::Tension;
  if (mode == BondFailure::Compression) return ManuscriptLabel::Compression;
  return Fn < 0 ? ManuscriptLabel::Tension : ManuscriptLabel::Compression;
}

const char* bond_failure_name(BondFailure f) {
  switch (f) {
    case BondFailure::Tension: return "tension";
    case BondFailure::Compression: return "compression";
    case BondFailure::Shear: return "shear";
    case BondFailure::Dissociated: return "dissociated";
    default: return "none";
  }
}

BondParams bond_params(double B, double h_min, double Rbar, double thickness, const HydrateProps& hp,
                       BondStiffnessRule rule) {
  BondParams b;
  b.B = B;
  b.Rtb = hp.q_t * B * thickness;  // [M] eq. 7c,d
  b.Rcb = hp.q_c * B * thickness;
  if (rule == BondStiffnessRule::TwoEt) {
    b.kn = 2.0 * hp.E * thickness;
  } else {
    const double hbar = bond_area(B, h_min, Rbar) / B;  // mean thickness
    b.kn = hp.E * B * thickness / hbar;
  }
  b.ks = kBondShearToNormal * b.kn;
  b.kr = rolling_stiffness(b.kn, B);
  return b;
}

double dissociation_rate(double P_Pa, double P_eq_Pa, double tau_d_s) {
  if (!(tau_d_s > 0)) throw ConfigError(fmt::format("dissociation time {:g} s: must be > 0", tau_d_s));
  return P_Pa < P_eq_Pa ? (P_eq_Pa - P_Pa) / (P_eq_Pa * tau_d_s) : 0.0;
}

}  // namespace mhbs::models
