// Loops that run on OpenMP threads when there is enough work and more than one thread is
// wanted, and as plain loops otherwise (a parallel region costs microseconds; idle OpenMP
// threads spin and steal the core from serial work such as the fluid solver).
#pragma once
#ifdef MHBS_HAVE_OPENMP
#include <omp.h>
#endif

namespace mhbs::parallel {

/// Threads used by parallel_for (set once per run; 1 = serial).
void set_threads(int n);
int threads();

constexpr long kMinItems = 2048;

template <class F>
inline void parallel_for(long n, F&& body, long min_items = kMinItems) {
#ifdef MHBS_HAVE_OPENMP
  if (threads() > 1 && n > min_items) {
#pragma omp parallel for schedule(static) num_threads(threads())
    for (long k = 0; k < n; ++k) body(k);
    return;
  }
#endif
  for (long k = 0; k < n; ++k) body(k);
}

/// Sum over k of body(k) (an integer count), in parallel when worthwhile.
template <class F>
inline long parallel_count(long n, F&& body, long min_items = kMinItems) {
  long total = 0;
#ifdef MHBS_HAVE_OPENMP
  if (threads() > 1 && n > min_items) {
#pragma omp parallel for schedule(static) num_threads(threads()) reduction(+ : total)
    for (long k = 0; k < n; ++k) total += body(k);
    return total;
  }
#endif
  for (long k = 0; k < n; ++k) total += body(k);
  return total;
}

}  // namespace mhbs::parallel
