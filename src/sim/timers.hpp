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

// Adds the thread CPU time of its scope to one counter (compute parts only: the MPI parts
// would count busy waiting).
class CpuTimer {
 public:
  explicit CpuTimer(double& slot) : slot_(slot), t0_(thread_cpu_now()) {}
  ~CpuTimer() { slot_ += thread_cpu_now() - t0_; }
  CpuTimer(const CpuTimer&) = delete;
  CpuTimer& operator=(const CpuTimer&) = delete;

 private:
  double& slot_;
  double t0_;
};

// Adds the time of its scope to one timer.
class ScopedTimer {
 public:
  explicit ScopedTimer(double& slot) : slot_(slot), t0_(wall_now()) {}
  ~ScopedTimer() { slot_ += wall_now() - t0_; }
  ScopedTimer(const ScopedTimer&) = delete;
  ScopedTimer& operator=(const ScopedTimer&) = delete;

 private:
  double& slot_;
  double t0_;
};

}  // namespace ccdm::sim
