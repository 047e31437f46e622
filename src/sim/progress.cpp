#include "progress.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <cstdio>

#include "timers.hpp"

namespace ccdm::sim {

Progress::Progress(bool enabled, double total_time)
    : enabled_(enabled), tty_(isatty(fileno(stderr)) != 0), total_time_(total_time), t_start_(wall_now()) {}

static std::string format_duration(double s) {
  if (!(s >= 0) || s > 1e8) return "?";
  const long long t = static_cast<long long>(s + 0.5);
  if (t >= 3600) return fmt::format("{}h{:02d}m", t / 3600, int((t % 3600) / 60));
  if (t >= 60) return fmt::format("{}m{:02d}s", t / 60, int(t % 60));
  return fmt::format("{}s", t);
}

void Progress::update(const std::string& phase, double time, long long step) {
  if (!enabled_) return;
  const double now = wall_now();
  if (step0_ < 0) {
    step0_ = step;
    time0_ = time;
  }
  const double interval = tty_ ? 0.5 : 10.0;
  if (now - last_print_ < interval) return;
  last_print_ = now;
  const double elapsed = now - t_start_;
  const double rate = elapsed > 0 ? double(step - step0_) / elapsed : 0.0;
  const double sim_rate = elapsed > 0 ? (time - time0_) / elapsed : 0.0;
  const double eta = sim_rate > 0 ? (total_time_ - time) / sim_rate : -1.0;
  const std::string line = fmt::format("ccdm: {:<10} t = {:.4f} / {:.4f} s  step {}  {:.0f} steps/s  ETA {}", phase,
                                       time, total_time_, step, rate, format_duration(eta));
  if (tty_) {
    std::fprintf(stderr, "\r%-100s", line.c_str());
    dirty_ = true;
  } else {
    std::fprintf(stderr, "%s\n", line.c_str());
  }
  std::fflush(stderr);
}

void Progress::finish() {
  if (enabled_ && tty_ && dirty_) std::fprintf(stderr, "\n");
}

}  // namespace ccdm::sim
