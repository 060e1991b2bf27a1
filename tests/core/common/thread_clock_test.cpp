// The thread CPU clock counts a thread's own work and not its waits: a sleeping thread's clock
// barely moves while the wall clock does, and work on another thread does not reach it.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <thread>

#include "core/common/thread_clock.h"

namespace devo {
namespace {

// Work that cannot be optimised away: the number of steps of a spin.
double Spin(int steps) {
  volatile double x = 1.0;
  for (int i = 0; i < steps; ++i) x = std::sqrt(x + 1.0);
  return x;
}

TEST(ThreadClock, CountsTheThreadsWorkAndNotItsWaits) {
  const double c0 = ThreadCpuMs();
  const auto w0 = std::chrono::steady_clock::now();
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  const double slept_cpu = ThreadCpuMs() - c0;
  const double slept_wall =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count();
  ASSERT_GE(slept_wall, 199.0);
  EXPECT_GE(slept_cpu, 0.0);
  EXPECT_LT(slept_cpu, 20.0) << "a sleep is not CPU time";

  // Another thread's spin is not this thread's time; this thread's own spin is.
  const double c1 = ThreadCpuMs();
  double other_cpu = 0;
  std::thread t([&] {
    const double a = ThreadCpuMs();
    Spin(10'000'000);
    other_cpu = ThreadCpuMs() - a;
  });
  t.join();
  const double waited_cpu = ThreadCpuMs() - c1;
  EXPECT_GT(other_cpu, 5.0) << "the spinning thread's own clock must have moved";
  EXPECT_LT(waited_cpu, 0.5 * other_cpu) << "the joining thread was charged the other's work";
  const double c2 = ThreadCpuMs();
  Spin(10'000'000);
  EXPECT_GT(ThreadCpuMs() - c2, 5.0);
}

}  // namespace
}  // namespace devo
