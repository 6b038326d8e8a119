#include "core/parallel.hpp"

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <ctime>
#include <exception>
#include <fcntl.h>
#include <memory>
#include <optional>
#include <sched.h>
#include <unistd.h>
#include <vector>

namespace mpcal
{

unsigned usable_cpus()
{
	cpu_set_t cpus;
	CPU_ZERO(&cpus);
	if (::sched_getaffinity(0, sizeof cpus, &cpus) != 0)
		return 1;
	const int n = CPU_COUNT(&cpus);
	return n > 1 ? static_cast<unsigned>(n) : 1u;
}

namespace
{

// The kernel's count of tasks running or ready to run now, this one among them; 0 when
// it cannot be read.
unsigned running_tasks()
{
	// "0.52 0.61 0.70 2/180 12345": tasks running or runnable / all tasks
	char b[160] = {0};
	const int fd = ::open("/proc/loadavg", O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return 0;
	const ssize_t got = ::read(fd, b, sizeof b - 1);
	::close(fd);
	unsigned running = 0;
	if (got <= 0 || std::sscanf(b, "%*s %*s %*s %u/", &running) != 1)
		return 0;
	return running;
}

} // namespace

unsigned idle_cpus()
{
	const unsigned usable = usable_cpus();
	if (usable < 2)
		return 1;
	// One look catches tasks that run for a moment: the programs a shell starts in the
	// same pipeline (a `| tee log`) while they load, a kernel worker. What keeps a CPU
	// busy is there at every look: the fewest of four, 100 us apart, while they find
	// one busy.
	unsigned fewest = 0;
	for (int look = 0; look < 4; ++look) {
		if (look > 0) {
			const timespec pause{0, 100 * 1000};
			::nanosleep(&pause, nullptr);
		}
		const unsigned running = running_tasks();
		if (running == 0)
			return usable;
		fewest = look == 0 ? running : std::min(fewest, running);
		if (fewest < usable)
			break;
	}
	const unsigned others = fewest - 1;
	return others + 1 >= usable ? 1u : usable - others;
}

namespace
{

struct BesideStart {
	std::function<void()> work;
	cpu_set_t all; // the creator's affinity, taken back at the start
	bool restore = false;
};

void *run_beside(void *arg)
{
	std::unique_ptr<BesideStart> start(static_cast<BesideStart *>(arg));
	if (start->restore)
		::sched_setaffinity(0, sizeof start->all, &start->all);
	start->work(); // the work catches its own errors: one escaping ends the process
	return nullptr;
}

} // namespace

BesideThread::BesideThread(std::function<void()> work, const char *name)
{
	auto start = std::make_unique<BesideStart>();
	start->work = std::move(work);
	CPU_ZERO(&start->all);
	const int here = ::sched_getcpu();
	pthread_attr_t attr;
	const bool have_attr = ::pthread_attr_init(&attr) == 0;
	if (have_attr && here >= 0 && ::sched_getaffinity(0, sizeof start->all, &start->all) == 0 &&
	    CPU_COUNT(&start->all) >= 2 && CPU_ISSET(here, &start->all)) {
		cpu_set_t others = start->all;
		CPU_CLR(here, &others);
		start->restore = ::pthread_attr_setaffinity_np(&attr, sizeof others, &others) == 0;
	}
	BesideStart *const arg = start.get();
	// an emulator or a kernel that refuses the affinity: a thread without one
	started_ = ::pthread_create(&thread_, have_attr ? &attr : nullptr, run_beside, arg) == 0;
	if (!started_ && start->restore) {
		start->restore = false;
		started_ = ::pthread_create(&thread_, nullptr, run_beside, arg) == 0;
	}
	if (have_attr)
		::pthread_attr_destroy(&attr);
	if (!started_)
		return;
	start.release(); // the thread's now
	::pthread_setname_np(thread_, name);
}

BesideThread::~BesideThread()
{
	join();
}

void BesideThread::join()
{
	if (started_)
		::pthread_join(thread_, nullptr);
	started_ = false;
}

void run_tasks(size_t n, const std::function<void(size_t)> &task)
{
	std::vector<std::exception_ptr> errors(n);
	std::atomic<size_t> next{0};
	const auto work = [&] {
		for (size_t i; (i = next.fetch_add(1)) < n;) {
			try {
				task(i);
			} catch (...) {
				errors[i] = std::current_exception();
			}
		}
	};
	std::optional<BesideThread> helper;
	if (n >= 2 && idle_cpus() >= 2)
		helper.emplace(work, "mpcal-tasks");
	work();
	if (helper)
		helper->join();
	for (const std::exception_ptr &e : errors)
		if (e)
			std::rethrow_exception(e);
}

} // namespace mpcal
