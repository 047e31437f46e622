// What the CPU running ccdm can do, for kernels compiled twice (baseline and
// __attribute__((target("avx2")))) and chosen at run time.
#pragma once

namespace ccdm {

// Whether this CPU has AVX2. Queried on first use (a function-local static: safe from other
// files' static initialisers, which may run before any of ccdm's).
inline bool cpu_has_avx2() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool v = [] {
    __builtin_cpu_init();
    return bool(__builtin_cpu_supports("avx2"));
  }();
  return v;
#else
  return false;
#endif
}

// Whether this CPU has AVX-512F (the foundation subset).
inline bool cpu_has_avx512f() {
#if defined(__x86_64__) && defined(__GNUC__)
  static const bool v = [] {
    __builtin_cpu_init();
    return bool(__builtin_cpu_supports("avx512f"));
  }();
  return v;
#else
  return false;
#endif
}

}  // namespace ccdm
