#include "mhbs/dem/psd.hpp"

#include <algorithm>
#include <cmath>

#include "mhbs/core/error.hpp"

namespace mhbs::dem {

void Psd::validate() const {
  if (diameter.size() != passing.size() || diameter.size() < 2)
    throw ConfigError("PSD: 'diameter' and 'passing' need the same length (at least 2)");
  for (size_t k = 0; k < diameter.size(); ++k) {
    if (!(diameter[k] > 0)) throw ConfigError("PSD: diameters must be > 0");
    if (k && !(diameter[k] > diameter[k - 1])) throw ConfigError("PSD: diameters must increase");
    if (k && passing[k] < passing[k - 1]) throw ConfigError("PSD: 'passing' must not decrease");
  }
  if (std::abs(passing.front()) > 1e-12 || std::abs(passing.back() - 1.0) > 1e-12)
    throw ConfigError("PSD: 'passing' must run from 0 to 1 (or 0 % to 100 %)");
}

double Psd::d_at(double f) const {
  for (size_t k = 1; k < passing.size(); ++k)
    if (passing[k] >= f && passing[k] > passing[k - 1]) {
      const double w = (f - passing[k - 1]) / (passing[k] - passing[k - 1]);
      return diameter[k - 1] + std::clamp(w, 0.0, 1.0) * (diameter[k] - diameter[k - 1]);
    }
  return diameter.back();
}

double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

std::vector<double> sample_diameters(const Psd& psd, size_t n, std::mt19937_64& rng) {
  psd.validate();
  // Number-weighted CDF on a fine table: dN ~ dF / d^2.
  const int m = 4000;
  const double d0 = psd.diameter.front(), d1 = psd.diameter.back();
  std::vector<double> dd(m + 1), cdf(m + 1, 0.0);
  auto F = [&](double d) {
    for (size_t k = 1; k < psd.diameter.size(); ++k)
      if (d <= psd.diameter[k])
        return psd.passing[k - 1] + (d - psd.diameter[k - 1]) / (psd.diameter[k] - psd.diameter[k - 1]) *
                                        (psd.passing[k] - psd.passing[k - 1]);
    return 1.0;
  };
  for (int k = 0; k <= m; ++k) dd[k] = d0 + (d1 - d0) * k / m;
  for (int k = 1; k <= m; ++k) {
    const double dm = 0.5 * (dd[k] + dd[k - 1]);
    cdf[k] = cdf[k - 1] + (F(dd[k]) - F(dd[k - 1])) / (dm * dm);
  }
  for (auto& c : cdf) c /= cdf[m];
  std::vector<double> out(n);
  for (size_t i = 0; i < n; ++i) {
    const double u = uniform01(rng);
    const auto it = std::upper_bound(cdf.begin(), cdf.end(), u);
    const int k = std::clamp(static_cast<int>(it - cdf.begin()), 1, m);
    const double w = cdf[k] > cdf[k - 1] ? (u - cdf[k - 1]) / (cdf[k] - cdf[k - 1]) : 0.5;
    out[i] = dd[k - 1] + w * (dd[k] - dd[k - 1]);
  }
  return out;
}

double mass_d_at(std::vector<double> d, double fraction) {
  if (d.empty()) return 0.0;
  std::sort(d.begin(), d.end());
  double total = 0;
  for (double x : d) total += x * x;
  double acc = 0;
  for (double x : d) {
    acc += x * x;
    if (acc >= fraction * total) return x;
  }
  return d.back();
}

}  // namespace mhbs::dem
