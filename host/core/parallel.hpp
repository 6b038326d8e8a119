// Work shared with a second CPU when the machine has one: the session's reader beside
// the detector (core/sample_pipe.hpp), the noise model's candidate fits.
#pragma once

#include <cstddef>
#include <functional>
#include <thread>

namespace mpcal
{

// The CPUs this process may run on (its affinity mask), at least 1.
unsigned usable_cpus();

// The usable CPUs that nothing else runs on now, at least 1: the usable ones less the
// other tasks the kernel has running or ready to run (/proc/loadavg's count, this one
// among them). A second thread pays only on such a CPU: beside a busy one the two
// threads take turns and pay for their hand-overs.
unsigned idle_cpus();

// A thread running work beside the calling thread, or no thread (not joinable) when the
// system has none to give (the caller then does the work itself). The kernel starts a
// thread on its creator's CPU, where the two would take turns until it moved: it moves
// off that CPU first thing, when another is usable, and may go anywhere afterwards (its
// affinity is restored: a CPU busy with something else does not hold it).
std::thread start_beside(std::function<void()> work);

// Runs task(0), ..., task(n - 1), each once, on the calling thread and, when there are
// two or more tasks and a second idle CPU, on one more thread, the tasks taken in their order
// by whichever thread is free. Returns when all have run; an exception of a task is
// rethrown then (that of the first such task in the order, as one thread running them
// in turn would meet it first).
void run_tasks(size_t n, const std::function<void(size_t)> &task);

} // namespace mpcal
