// Wall-clock timers per part of a step (SPEC.md run.json `timers`), always on and cheap.
#pragma once
#include <time.h>

#include <chrono>

namespace ccdm::sim {

struct Timers {
  double contact = 0, neighbor = 0, integrate = 0, gas = 0, coupling = 0, comm = 0, output = 0;
};

inline double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// CPU seconds of the calling thread (not inflated by waiting or by other processes sharing
// the core: the per-rank work measure of the load balance).
inline double thread_cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Adds the time of its scope, read from the clock Now, to one counter.
template <double (*Now)()>
class ScopeClock {
 public:
  explicit ScopeClock(double& slot) : slot_(slot), t0_(Now()) {}
  ~ScopeClock() { slot_ += Now() - t0_; }
  ScopeClock(const ScopeClock&) = delete;
  ScopeClock& operator=(const ScopeClock&) = delete;

 private:
  double& slot_;
  double t0_;
};

// Wall time of a scope into one timer.
using ScopedTimer = ScopeClock<wall_now>;
// Thread CPU time of a scope (compute parts only: the MPI parts would count busy waiting).
using CpuTimer = ScopeClock<thread_cpu_now>;

}  // namespace ccdm::sim
