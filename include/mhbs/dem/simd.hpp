// The vector instruction set of the DEM's pair pass and integrator. Every choice gives the
// same bits (the same operations per lane, no FMA: -ffp-contract=off); tests compare them.
#pragma once

#include <string>

namespace mhbs::dem {

enum class VectorIsa { Baseline, Avx2, Avx512 };

/// True if this CPU runs `isa`.
bool cpu_has(VectorIsa isa);
/// The set in use: the best this CPU has, or the environment's MHBS_DEM_SIMD ("baseline",
/// "avx2" or "avx512"), or set_vector_isa's.
VectorIsa vector_isa();
/// Choose the set (tests, benchmarks); throws ConfigError if this CPU lacks it.
void set_vector_isa(VectorIsa isa);
std::string isa_name(VectorIsa isa);

}  // namespace mhbs::dem
