// The clocks of the project: message timestamps (monotonic and wall, ns) and elapsed seconds.
#pragma once

#include <chrono>
#include <cstdint>

namespace kinema::msgs {

// steady_clock now, ns since its epoch (t_mono of every message).
inline int64_t MonotonicNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// system_clock now, ns since the Unix epoch (t_wall of messages and recordings).
inline int64_t WallNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Seconds from `start` to now on the steady clock.
inline double SecondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// A steady_clock time point as seconds since that clock's epoch.
inline double MonotonicSeconds(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(t.time_since_epoch()).count();
}

}  // namespace kinema::msgs
