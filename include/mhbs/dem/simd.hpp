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

/// NAME PARAMS compiled three times from the always_inline NAME##_body: for AVX-512 (avx512f,
/// avx512vl, avx512dq; what cpu_has(Avx512) checks), AVX2 and the SSE2 baseline; NAME calls the
/// build vector_isa() names. Loops that vectorize get the wider vectors; the bits are the same.
#define MHBS_ISA_DISPATCH(RET, NAME, PARAMS, ARGS)                                                  \
  __attribute__((target("avx512f,avx512vl,avx512dq"))) inline RET NAME##_avx512 PARAMS {          \
    return NAME##_body ARGS;                                                                       \
  }                                                                                                \
  __attribute__((target("avx2"))) inline RET NAME##_avx2 PARAMS { return NAME##_body ARGS; }       \
  inline RET NAME##_base PARAMS { return NAME##_body ARGS; }                                       \
  inline RET NAME PARAMS {                                                                         \
    switch (::mhbs::dem::vector_isa()) {                                                           \
      case ::mhbs::dem::VectorIsa::Avx512: return NAME##_avx512 ARGS;                              \
      case ::mhbs::dem::VectorIsa::Avx2: return NAME##_avx2 ARGS;                                  \
      default: return NAME##_base ARGS;                                                            \
    }                                                                                              \
  }
