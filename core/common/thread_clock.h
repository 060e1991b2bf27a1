// CPU time of the calling thread: what a stage costs, apart from the time it waited for a core
// while other threads ran (a stage's wall time on a busy 2-core machine is mostly that wait).
#pragma once

namespace devo {

/// Milliseconds of CPU the calling thread has used since it started (CLOCK_THREAD_CPUTIME_ID).
double ThreadCpuMs();

}  // namespace devo
