#include "core/parallel.hpp"

#include <atomic>
#include <cstdio>
#include <exception>
#include <fcntl.h>
#include <sched.h>
#include <system_error>
#include <thread>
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

unsigned idle_cpus()
{
	const unsigned usable = usable_cpus();
	if (usable < 2)
		return 1;
	// "0.52 0.61 0.70 2/180 12345": tasks running or runnable / all tasks
	char b[160] = {0};
	const int fd = ::open("/proc/loadavg", O_RDONLY | O_CLOEXEC);
	if (fd < 0)
		return usable;
	const ssize_t got = ::read(fd, b, sizeof b - 1);
	::close(fd);
	unsigned running = 0;
	if (got <= 0 || std::sscanf(b, "%*s %*s %*s %u/", &running) != 1 || running == 0)
		return usable;
	const unsigned others = running - 1;
	return others + 1 >= usable ? 1u : usable - others;
}

namespace
{

void leave_cpu(int cpu)
{
	if (cpu < 0 || ::sched_getcpu() != cpu)
		return;
	cpu_set_t all;
	CPU_ZERO(&all);
	if (::sched_getaffinity(0, sizeof all, &all) != 0 || CPU_COUNT(&all) < 2 ||
	    !CPU_ISSET(cpu, &all))
		return;
	cpu_set_t others = all;
	CPU_CLR(cpu, &others);
	// a thread's own affinity: the kernel moves it before the call returns
	if (::sched_setaffinity(0, sizeof others, &others) == 0)
		::sched_setaffinity(0, sizeof all, &all);
}

} // namespace

std::thread start_beside(std::function<void()> work)
{
	const int here = ::sched_getcpu();
	try {
		return std::thread([here, work = std::move(work)] {
			leave_cpu(here);
			work();
		});
	} catch (const std::system_error &) {
		return std::thread();
	}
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
	std::thread helper;
	if (n >= 2 && idle_cpus() >= 2)
		helper = start_beside(work);
	work();
	if (helper.joinable())
		helper.join();
	for (const std::exception_ptr &e : errors)
		if (e)
			std::rethrow_exception(e);
}

} // namespace mpcal
