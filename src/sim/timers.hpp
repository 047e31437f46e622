// Wall-clock timers per part of a step (SPEC.md run.json `timers`), always on and cheap.
#pragma once
#include <chrono>

namespace ccdm::sim {

struct Timers {
  double contact = 0, neighbor = 0, integrate = 0, gas = 0, coupling = 0, comm = 0, output = 0;
};

inline double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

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
