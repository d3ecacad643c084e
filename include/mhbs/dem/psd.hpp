// Particle-size distribution: a sieve curve (mass fraction passing vs diameter) and
// number-weighted sampling of diameters so that the mass of the sample follows the curve
// (2D: mass ~ d^2, so the number density is the mass density / d^2).
#pragma once
#include <cstdint>
#include <random>
#include <vector>

namespace mhbs::dem {

struct Psd {
  std::vector<double> diameter;  ///< [m], ascending
  std::vector<double> passing;   ///< mass fraction passing, ascending from 0 to 1
  /// Diameter at a mass fraction passing (d50: 0.5), linear interpolation.
  double d_at(double fraction) const;
  /// Uniformity coefficient d60/d10.
  double cu() const { return d_at(0.6) / d_at(0.1); }
  /// Throws ConfigError unless sizes match, d > 0 ascending, passing from 0 to 1 non-decreasing.
  void validate() const;
};

/// Uniform [0, 1) from 53 random bits (the same on every platform).
double uniform01(std::mt19937_64& rng);

/// n diameters drawn from the PSD.
std::vector<double> sample_diameters(const Psd& psd, size_t n, std::mt19937_64& rng);

/// d50 (by mass) and Cu of a set of diameters, for reporting what was generated.
double mass_d_at(std::vector<double> d, double fraction);

}  // namespace mhbs::dem
