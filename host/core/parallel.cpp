#include "core/parallel.hpp"

#include <atomic>
#include <exception>
#include <sched.h>
#include <system_error>
#include <thread>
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
	if (n >= 2 && usable_cpus() >= 2) {
		try {
			helper = std::thread(work);
		} catch (const std::system_error &) { // no thread to be had: all on this one
		}
	}
	work();
	if (helper.joinable())
		helper.join();
	for (const std::exception_ptr &e : errors)
		if (e)
			std::rethrow_exception(e);
}

} // namespace mpcal
