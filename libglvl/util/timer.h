// Wall-clock timing.
#pragma once

#include <chrono>

namespace glvl {

// Measures elapsed wall-clock time from construction or the last Restart().
class Timer {
 public:
  Timer() : start_(Clock::now()) {}
  void Restart() { start_ = Clock::now(); }
  double Seconds() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

}  // namespace glvl
