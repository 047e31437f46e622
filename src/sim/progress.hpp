// The progress line of rank 0 (SPEC.md): on a terminal one updating line (phase, simulated
// time, steps/s, ETA); otherwise a plain line at most every 10 s of wall time.
#pragma once
#include <string>

namespace ccdm::sim {

class Progress {
 public:
  Progress(bool enabled, double total_time);
  // Called often; prints only when due. `time` is the simulated time so far.
  void update(const std::string& phase, double time, long long step);
  void finish();

 private:
  bool enabled_;
  bool tty_;
  double total_time_;
  double t_start_;
  double last_print_ = -1e300;
  long long step0_ = -1;
  double time0_ = 0;
  bool dirty_ = false;
};

}  // namespace ccdm::sim
