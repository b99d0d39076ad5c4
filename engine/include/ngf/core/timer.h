// A monotonic wall-clock timer (std::chrono::steady_clock).
#ifndef NGF_CORE_TIMER_H_
#define NGF_CORE_TIMER_H_

#include <chrono>

namespace ngf {

class Timer {
 public:
  Timer() : start_(Clock::now()) {}
  void Reset() { start_ = Clock::now(); }
  // Seconds since construction or the last Reset().
  double ElapsedSeconds() const {
    return std::chrono::duration<double>(Clock::now() - start_).count();
  }
  double ElapsedMs() const { return ElapsedSeconds() * 1e3; }

 private:
  using Clock = std::chrono::steady_clock;
  Clock::time_point start_;
};

}  // namespace ngf

#endif  // NGF_CORE_TIMER_H_
