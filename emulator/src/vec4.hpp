// satmd emulator: 4 doubles side by side in GCC's vector types, for the loops of
// sweep_indices.cpp (the analysis's FFT and sums) and sensors.cpp (the normal draws), each
// built with an AVX2 clone chosen at run time (SATMD_CLONES). The operators are the scalar
// IEEE operations lane by lane and those files are compiled without FMA contraction, so a
// clone gives the baseline's bits. clang (the sanitizer build) compiles the baseline alone:
// clang 14 refuses the vector helpers' calls inside a clone without AVX.
#pragma once

#include <cstring>

#if defined(__clang__)
#define SATMD_CLONES
#else
#define SATMD_CLONES __attribute__((target_clones("avx2", "default")))
#endif

namespace satmd::emu::vec4 {

typedef double v4d __attribute__((vector_size(32))); // one AVX2 register, or 2 x SSE2
typedef long long v4i __attribute__((vector_size(32)));
typedef unsigned long long v4u __attribute__((vector_size(32)));

[[gnu::always_inline]] inline v4d ld(const double *p) {
    v4d v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
[[gnu::always_inline]] inline void st(double *p, v4d v) { std::memcpy(p, &v, sizeof v); }

} // namespace satmd::emu::vec4
