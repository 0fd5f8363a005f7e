// CHROMASWEEP_CLONES: a function so marked is compiled for AVX-512, AVX2 and
// the baseline, and the build for the CPU at hand is picked at load time
// (GCC's target_clones). Clang cannot clone a function template; its one
// build here, the fuzz build, does without.
#pragma once

#if defined(__clang__)
#define CHROMASWEEP_CLONES
#else
#define CHROMASWEEP_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#endif
