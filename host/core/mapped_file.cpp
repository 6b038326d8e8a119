#include "core/mapped_file.hpp"

#include "core/errors.hpp"
#include "core/quote.hpp"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>
#include <sys/mman.h>
#include <unistd.h>

namespace mpcal
{

namespace
{

// The windows mapped now, for the SIGBUS handler: a fixed table it reads without locks
// (a slot's bounds are published after its message, and cleared before it is reused).
struct Guarded {
	std::atomic<uintptr_t> begin{0}, end{0};
	char message[600] = {0};
	size_t length = 0;
};
constexpr int kGuardSlots = 8;
Guarded g_guarded[kGuardSlots];
std::mutex g_guard_mutex; // taking and giving back slots

struct sigaction g_previous {
};

extern "C" void on_sigbus(int sig, siginfo_t *info, void *context)
{
	const auto at = reinterpret_cast<uintptr_t>(info->si_addr);
	for (Guarded &g : g_guarded) {
		const uintptr_t b = g.begin.load(std::memory_order_acquire);
		if (b && at >= b && at < g.end.load(std::memory_order_acquire)) {
			ssize_t ignored = ::write(STDERR_FILENO, g.message, g.length);
			(void)ignored;
			::_exit(kExitIoErr);
		}
	}
	// not a mapped input's: what would have happened without this handler
	if (g_previous.sa_flags & SA_SIGINFO) {
		if (g_previous.sa_sigaction) {
			g_previous.sa_sigaction(sig, info, context);
			return;
		}
	} else if (g_previous.sa_handler != SIG_DFL && g_previous.sa_handler != SIG_IGN) {
		g_previous.sa_handler(sig);
		return;
	}
	::signal(sig, SIG_DFL); // the faulting access runs again and ends the process
}

int guard(const char *b, const char *e, const std::string &path)
{
	static std::once_flag installed;
	std::call_once(installed, [] {
		struct sigaction sa {
		};
		sa.sa_sigaction = on_sigbus;
		sa.sa_flags = SA_SIGINFO;
		sigemptyset(&sa.sa_mask);
		::sigaction(SIGBUS, &sa, &g_previous);
	});
	std::lock_guard<std::mutex> lock(g_guard_mutex);
	for (int k = 0; k < kGuardSlots; ++k) {
		Guarded &g = g_guarded[k];
		if (g.begin.load(std::memory_order_relaxed))
			continue;
		const std::string m = "mpcal: " + terminal_safe(path) +
		                      ": the file was cut short while it was read\n";
		g.length = std::min(m.size(), sizeof g.message);
		std::memcpy(g.message, m.data(), g.length);
		g.end.store(reinterpret_cast<uintptr_t>(e), std::memory_order_release);
		g.begin.store(reinterpret_cast<uintptr_t>(b), std::memory_order_release);
		return k;
	}
	return -1; // more inputs mapped than slots: this one unguarded
}

void unguard(int k)
{
	if (k < 0)
		return;
	std::lock_guard<std::mutex> lock(g_guard_mutex);
	g_guarded[k].begin.store(0, std::memory_order_release);
	g_guarded[k].end.store(0, std::memory_order_release);
}

// 2 MiB a window: above the longest line (1 MiB), and the memory it maps stays small.
constexpr size_t kWindowBytes = 2u << 20;

} // namespace

MappedWindow::MappedWindow(int fd, uint64_t size, const std::string &path)
    : fd_(fd), size_(size), path_(path)
{
}

MappedWindow::~MappedWindow()
{
	unmap();
}

void MappedWindow::unmap()
{
	if (!map_)
		return;
	unguard(guard_);
	guard_ = -1;
	::munmap(map_, map_len_);
	map_ = nullptr;
}

bool MappedWindow::map_from(uint64_t from, size_t min_bytes)
{
	unmap();
	static const uint64_t page = static_cast<uint64_t>(::sysconf(_SC_PAGESIZE));
	base_ = from / page * page;
	const uint64_t want = std::max<uint64_t>(kWindowBytes, from - base_ + min_bytes);
	map_len_ = static_cast<size_t>(std::min<uint64_t>(want, size_ - base_));
	at_end_ = base_ + map_len_ == size_;
	if (map_len_ == 0) {
		begin_ = end_ = nullptr;
		return true;
	}
	// Not MAP_POPULATE: populating a whole window at once held the reader for 0.2-0.5
	// ms at each slide, longer than the detector on the other thread waits well, and
	// mapped the windows' overlap twice; the pages fault in as the parser reaches them,
	// 64 KiB at a time (the kernel's fault-around).
	void *m = ::mmap(nullptr, map_len_, PROT_READ, MAP_PRIVATE, fd_, static_cast<off_t>(base_));
	if (m == MAP_FAILED)
		return false;
	map_ = static_cast<char *>(m);
	begin_ = map_ + (from - base_);
	end_ = map_ + map_len_;
	guard_ = guard(map_, end_, path_);
	return true;
}

} // namespace mpcal
