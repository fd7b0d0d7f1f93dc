// CPU and wall clocks of one evaluation (EvaluationOutput's cpu_time, wall_time, step_time, collide_time).
#pragma once

#include <time.h>

#include <chrono>

namespace simcore {

// CPU seconds of the calling thread (evaluations run on several threads at once)
inline double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + ts.tv_nsec * 1e-9;
}

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace simcore
