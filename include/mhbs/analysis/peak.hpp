// The peak of a loading history measured at every coupling interval, not at the output rows.
// A bonded CU test fails by a cascade that takes q from its peak to 60 % of it within 0.1 %
// axial strain, so the maximum over rows written every 0.1 % strain sits anywhere below the
// peak (up to 10 % on the 6000-disk reference; docs/studies/reconcile/peak_sampling.md). The
// wall stresses also carry an interval-scale noise (about 0.4 % of q), so the raw per-interval
// maximum would read the noise: the peak is the maximum of the running mean over a fixed strain
// window, which is independent of the output interval and of the loading rate.
#pragma once
#include <deque>
#include <vector>

#include "mhbs/core/checkpoint.hpp"

namespace mhbs::analysis {

class WindowedPeak {
 public:
  /// `window`: strain width of the running mean (0: every sample alone); `companions`: how many
  /// other quantities are averaged over the same window and reported at the peak.
  explicit WindowedPeak(double window = 5e-5, size_t companions = 0);
  /// One sample at axial strain `strain` (non-decreasing from call to call). Means count once
  /// the samples span the window (no peak before: a shorter history has none).
  void add(double strain, double value, const std::vector<double>& companions = {});
  bool has_peak() const { return has_; }
  double peak() const { return peak_; }                 ///< max of the window mean
  double strain_at_peak() const { return strain_at_; }  ///< the window's mean strain there
  const std::vector<double>& companions_at_peak() const { return comp_at_; }
  double window() const { return window_; }

  void save(BinaryWriter& w) const;
  void load(BinaryReader& r);

 private:
  struct Sample {
    double strain, value;
    std::vector<double> comp;
  };
  double window_;
  size_t ncomp_;
  std::deque<Sample> buf_;
  bool started_ = false, has_ = false;
  double first_ = 0;  ///< strain of the first sample
  double peak_ = 0, strain_at_ = 0;
  std::vector<double> comp_at_;
};

}  // namespace mhbs::analysis
