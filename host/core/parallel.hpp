// Work shared with a second CPU when the machine has one: the session's reader beside
// the detector (core/sample_pipe.hpp), the noise model's candidate fits.
#pragma once

#include <cstddef>
#include <functional>
#include <pthread.h>

namespace mpcal
{

// The CPUs this process may run on (its affinity mask), at least 1.
unsigned usable_cpus();

// The usable CPUs that nothing else runs on now, at least 1: the usable ones less the
// other tasks the kernel has running or ready to run (/proc/loadavg's count, this one
// among them; the fewest of up to four looks within 0.3 ms, so that a task that runs
// for a moment does not count). A second thread pays only on such a CPU: beside a busy
// one the two threads take turns and pay for their hand-overs.
unsigned idle_cpus();

// A thread running work beside the calling thread, or none (running() false) when the
// system has no thread to give: the caller then does the work itself. The kernel puts a
// new thread on its creator's CPU, where it waits while the creator computes (up to
// milliseconds, until the load balancer moves it), so it is created allowed only on the
// other CPUs and takes the whole affinity mask back as it starts: a CPU that turns
// busy later does not hold it. The destructor joins it. name (up to 15 characters) is
// the thread's in top -H, ps -L and perf.
class BesideThread
{
      public:
	BesideThread(std::function<void()> work, const char *name);
	BesideThread(const BesideThread &) = delete;
	BesideThread &operator=(const BesideThread &) = delete;
	~BesideThread();

	bool running() const
	{
		return started_;
	}
	void join();

      private:
	pthread_t thread_{};
	bool started_ = false;
};

// Runs task(0), ..., task(n - 1), each once, on the calling thread and, when there are
// two or more tasks and a second idle CPU, on one more thread, the tasks taken in their order
// by whichever thread is free. Returns when all have run; an exception of a task is
// rethrown then (that of the first such task in the order, as one thread running them
// in turn would meet it first).
void run_tasks(size_t n, const std::function<void(size_t)> &task);

} // namespace mpcal
