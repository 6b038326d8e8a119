// mpcal capture: record adisd's CAN stream from a SocketCAN interface as a candump
// log (byte for byte what candump -l writes) and show the poses found so far.
#include "app/commands.hpp"
#include "core/detect.hpp"
#include "core/errors.hpp"
#include "core/sample_collector.hpp"
#include "core/user_file.hpp"

#include "mpcal/can_layout.h"
#include "mpcal/candump.h"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <iostream>
#include <memory>

namespace mpcal
{

// Opens a raw CAN socket bound to iface with CAN FD frames enabled. Throws
// Error(kExitUnavailable) when the kernel has no PF_CAN (this returns -1 only via
// exceptions, never a half-open socket).
int open_can_socket(const std::string &iface);

namespace
{

volatile std::sig_atomic_t g_stop = 0;
extern "C" void on_signal(int)
{
	g_stop = 1;
}

struct CaptureArgs {
	std::string iface, output;
	double duration = 0;
	unsigned node = 1;
	double report_s = 2.0;
};

// The poses the detector finds in what has arrived so far.
void report_poses(const CanSampleStream &stream, const std::string &iface)
{
	try {
		const Detection d = detect(stream.snapshot(iface), DetectOptions{});
		std::cerr << ", " << d.kept_static() << " poses so far";
		for (auto it = d.intervals.rbegin(); it != d.intervals.rend(); ++it)
			if (it->kept) {
				std::cerr << " (last " << it->t0 << "-" << it->t1 << " s)";
				break;
			}
	} catch (const Error &) {
		// too early for a detection: keep capturing
	}
}

mpcal_can_frame from_linux(const canfd_frame &f, bool fd)
{
	mpcal_can_frame m{};
	m.flags = 0;
	if (f.can_id & CAN_EFF_FLAG) {
		m.id = f.can_id & CAN_EFF_MASK;
		m.flags |= MPCAL_CANF_EFF;
	} else {
		m.id = f.can_id & CAN_SFF_MASK;
	}
	if (f.can_id & CAN_RTR_FLAG)
		m.flags |= MPCAL_CANF_RTR;
	if (f.can_id & CAN_ERR_FLAG) {
		m.flags |= MPCAL_CANF_ERR;
		m.id = f.can_id & CAN_ERR_MASK;
	}
	m.len = f.len;
	if (fd) {
		m.flags |= MPCAL_CANF_FD;
		if (f.flags & CANFD_BRS)
			m.flags |= MPCAL_CANF_BRS;
		if (f.flags & CANFD_ESI)
			m.flags |= MPCAL_CANF_ESI;
	}
	std::memcpy(m.data, f.data, f.len > 64 ? 64 : f.len);
	return m;
}

int run_capture(CaptureArgs &a)
{
	const int fd = open_can_socket(a.iface);
	FILE *out = nullptr;
	try {
		out = fopen_user_output(a.output).release();
	} catch (...) {
		::close(fd);
		throw;
	}
	std::signal(SIGINT, on_signal);
	std::signal(SIGTERM, on_signal);
	// The readers' own path: a stream adisd already calibrated is taken back to
	// nominal from its raw words or refused, exactly as mpcal fit would later.
	CanSampleStream stream(a.node, false);
	timeval start{};
	gettimeofday(&start, nullptr);
	double next_report = a.report_s;
	size_t frames = 0;
	auto elapsed = [&] {
		timeval now{};
		gettimeofday(&now, nullptr);
		return static_cast<double>(now.tv_sec - start.tv_sec) +
		       1e-6 * (now.tv_usec - start.tv_usec);
	};
	while (!g_stop && !(a.duration > 0 && elapsed() >= a.duration)) {
		pollfd p{fd, POLLIN, 0};
		const int pr = ::poll(&p, 1, 200);
		if (pr < 0 && errno != EINTR)
			throw Error(kExitIoErr,
			            "capture: poll: " + std::string(std::strerror(errno)));
		if (pr > 0) {
			canfd_frame f{};
			const ssize_t n = ::read(fd, &f, sizeof f);
			if (n < 0 && errno != EINTR)
				throw Error(kExitIoErr,
				            "capture: read: " + std::string(std::strerror(errno)));
			if (n == CAN_MTU || n == CANFD_MTU) {
				timeval tv{};
				gettimeofday(&tv, nullptr);
				const mpcal_can_frame m = from_linux(f, n == CANFD_MTU);
				const uint64_t t_us = static_cast<uint64_t>(tv.tv_sec) * 1000000u +
				                      static_cast<uint64_t>(tv.tv_usec);
				if (mpcal_candump_write(out, t_us, a.iface.c_str(), &m) != 0)
					throw Error(kExitIoErr, a.output + ": write failed");
				++frames;
				stream.push(m);
			}
		}
		if (elapsed() >= next_report) {
			next_report += a.report_s;
			std::cerr << "\r" << frames << " frames, " << stream.samples()
			          << " samples";
			if (stream.samples() > 400)
				report_poses(stream, a.iface);
			if (stream.calibrated_refused())
				std::cerr
				    << ", " << stream.calibrated_refused()
				    << " calibrated by adisd, refused (record with its calibration "
				       "off to fit)";
			std::cerr << "      " << std::flush;
		}
	}
	std::fflush(out);
	const bool err = std::ferror(out) != 0;
	std::fclose(out);
	::close(fd);
	std::cerr << "\nmpcal: captured " << frames << " frames -> " << a.output << "\n";
	if (err)
		throw Error(kExitIoErr, a.output + ": write failed");
	return kExitOk;
}

} // namespace

int open_can_socket(const std::string &iface)
{
	const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
	if (fd < 0)
		throw Error(kExitUnavailable,
		            "capture: no SocketCAN on this machine: socket(PF_CAN): " +
		                std::string(std::strerror(errno)));
	const int on = 1;
	// FD frames too (adisd's FD mode); a kernel without FD support still gives classic.
	(void)::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on);
	const unsigned idx = if_nametoindex(iface.c_str());
	if (idx == 0) {
		::close(fd);
		throw Error(kExitUnavailable, "capture: no CAN interface '" + iface + "'");
	}
	sockaddr_can addr{};
	addr.can_family = AF_CAN;
	addr.can_ifindex = static_cast<int>(idx);
	if (::bind(fd, reinterpret_cast<sockaddr *>(&addr), sizeof addr) != 0) {
		const int e = errno;
		::close(fd);
		throw Error(kExitUnavailable, "capture: bind " + iface + ": " + std::strerror(e));
	}
	return fd;
}

void register_capture(CLI::App &app, CommandSet &cmds)
{
	auto a = std::make_shared<CaptureArgs>();
	CLI::App *c = app.add_subcommand(
	    "capture", "Record adisd's CAN stream as a candump log, showing the poses found");
	c->description(
	    "Listens on a SocketCAN interface (classic and FD frames), writes every frame\n"
	    "to FILE in can-utils candump -l format, reassembles adisd's samples and every\n"
	    "few seconds prints how many static poses the detector has found so far.\n"
	    "Stops on Ctrl-C / SIGTERM or after --duration seconds.");
	c->add_option("--can", a->iface, "SocketCAN interface, e.g. can0")->required();
	c->add_option("-o,--output", a->output, "candump log to write")->required();
	c->add_option("--duration", a->duration, "Stop after S seconds (0 = until interrupted)")
	    ->check(CLI::NonNegativeNumber);
	c->add_option("--can-node", a->node, "adisd node id")
	    ->capture_default_str()
	    ->check(CLI::Range(1, 63));
	c->add_option("--report", a->report_s, "Seconds between progress lines")
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->callback([a, &cmds] { cmds.run = [a] { return run_capture(*a); }; });
}

} // namespace mpcal
