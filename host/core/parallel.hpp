// Work shared with a second CPU when the machine has one: the session's reader beside
// the detector (core/sample_pipe.hpp), the noise model's candidate fits.
#pragma once

#include <cstddef>
#include <functional>

namespace mpcal
{

// The CPUs this process may run on (its affinity mask), at least 1.
unsigned usable_cpus();

// Runs task(0), ..., task(n - 1), each once, on the calling thread and, when there are
// two or more tasks and a second CPU, on one more thread, the tasks taken in their order
// by whichever thread is free. Returns when all have run; an exception of a task is
// rethrown then (that of the first such task in the order, as one thread running them
// in turn would meet it first).
void run_tasks(size_t n, const std::function<void(size_t)> &task);

} // namespace mpcal
