#include "mhbs/analysis/peak.hpp"

#include <stdexcept>
#include <string>

namespace mhbs::analysis {

WindowedPeak::WindowedPeak(double window, size_t companions) : window_(window), ncomp_(companions) {
  if (!(window >= 0)) throw std::invalid_argument("WindowedPeak: the window must be >= 0");
}

void WindowedPeak::add(double strain, double value, const std::vector<double>& companions) {
  if (companions.size() != ncomp_) throw std::invalid_argument("WindowedPeak: wrong number of companions");
  if (!buf_.empty() && buf_.back().strain == strain && buf_.back().value == value) return;  // the same state again
  if (!started_) {
    started_ = true;
    first_ = strain;
  }
  buf_.push_back({strain, value, companions});
  while (buf_.size() > 1 && buf_.front().strain <= strain - window_) buf_.pop_front();
  if (strain - first_ < window_) return;  // a mean over less than the window would read the start's noise
  // The sums are taken afresh over the window (a few dozen samples), so the mean does not
  // carry the round-off of a running sum and a restart continues with the same bits.
  double e = 0, v = 0;
  std::vector<double> c(ncomp_, 0.0);
  for (const auto& s : buf_) {
    e += s.strain;
    v += s.value;
    for (size_t k = 0; k < ncomp_; ++k) c[k] += s.comp[k];
  }
  const double n = static_cast<double>(buf_.size());
  v /= n;
  if (has_ && !(v > peak_)) return;
  has_ = true;
  peak_ = v;
  strain_at_ = e / n;
  for (auto& x : c) x /= n;
  comp_at_ = std::move(c);
}

void WindowedPeak::save(BinaryWriter& w) const {
  w.put(window_);
  w.put<uint64_t>(ncomp_);
  w.put<uint64_t>(buf_.size());
  for (const auto& s : buf_) {
    w.put(s.strain);
    w.put(s.value);
    w.put_vec(s.comp);
  }
  w.put<int32_t>(started_ ? 1 : 0);
  w.put(first_);
  w.put<int32_t>(has_ ? 1 : 0);
  w.put(peak_);
  w.put(strain_at_);
  w.put_vec(comp_at_);
}

void WindowedPeak::load(BinaryReader& r) {
  window_ = r.get<double>();
  ncomp_ = r.get<uint64_t>();
  const auto n = r.get<uint64_t>();
  buf_.clear();
  for (uint64_t k = 0; k < n; ++k) {
    Sample s;
    s.strain = r.get<double>();
    s.value = r.get<double>();
    s.comp = r.get_vec<double>();
    buf_.push_back(std::move(s));
  }
  started_ = r.get<int32_t>() != 0;
  first_ = r.get<double>();
  has_ = r.get<int32_t>() != 0;
  peak_ = r.get<double>();
  strain_at_ = r.get<double>();
  comp_at_ = r.get_vec<double>();
}

}  // namespace mhbs::analysis
