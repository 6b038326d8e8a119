// mpcal capture: record adisd's CAN stream from a SocketCAN interface as a candump
// log (byte for byte what candump -l writes), or replay such a log, and guide the
// session (core/capture_guide.hpp; the drawing in capture_view.cpp).
#include "app/capture_view.hpp"
#include "app/commands.hpp"
#include "core/capture_guide.hpp"
#include "core/detect.hpp"
#include "core/errors.hpp"
#include "core/noise_source.hpp"
#include "core/sample_collector.hpp"
#include "core/units.hpp"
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
#include <cmath>
#include <csignal>
#include <cstring>
#include <ctime>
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
	g_stop = g_stop + 1; // counted: a second signal also ends the final drain
}

struct CaptureArgs {
	std::string iface, output, replay;
	double duration = 0;
	unsigned node = 1;
	double speed = 1.0;
	double target_sigma = GuideOptions::kDefaultTargetSigma;
	std::string model = "eq10";
	double distinct_tol_deg = AccelCalOptions{}.distinct_tol_deg;
	InputArgs ia; // the gravity options
	DetectArgs da;
};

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

double monotonic_s()
{
	timespec ts{};
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Where the frames come from: the SocketCAN interface (each frame also written to
// the candump log) or a candump log replayed at a multiple of its own pace.
class FrameSource
{
      public:
	virtual ~FrameSource() = default;
	// Waits at most wait_s for the next frame: 1 with *f, 0 for none yet, -1 at the
	// end of the stream.
	virtual int next(mpcal_can_frame &f, double wait_s) = 0;
	size_t damaged = 0; // replay: malformed lines skipped
	std::string last_damage;
};

class SocketSource : public FrameSource
{
      public:
	SocketSource(const std::string &iface, const std::string &output)
	    : iface_(iface), path_(output)
	{
		fd_ = open_can_socket(iface);
		try {
			out_ = fopen_user_output(output).release();
		} catch (...) {
			::close(fd_);
			throw;
		}
	}
	~SocketSource() override
	{
		if (out_)
			std::fclose(out_);
		::close(fd_);
	}
	int next(mpcal_can_frame &m, double wait_s) override
	{
		pollfd p{fd_, POLLIN, 0};
		const int pr = ::poll(&p, 1, static_cast<int>(wait_s * 1000));
		if (pr < 0 && errno != EINTR)
			throw Error(kExitIoErr,
			            "capture: poll: " + std::string(std::strerror(errno)));
		if (pr <= 0)
			return 0;
		canfd_frame f{};
		const ssize_t n = ::read(fd_, &f, sizeof f);
		if (n < 0 && errno != EINTR)
			throw Error(kExitIoErr,
			            "capture: read: " + std::string(std::strerror(errno)));
		if (n != CAN_MTU && n != CANFD_MTU)
			return 0;
		timeval tv{};
		gettimeofday(&tv, nullptr);
		m = from_linux(f, n == CANFD_MTU);
		const uint64_t t_us =
		    static_cast<uint64_t>(tv.tv_sec) * 1000000u + static_cast<uint64_t>(tv.tv_usec);
		if (mpcal_candump_write(out_, t_us, iface_.c_str(), &m) != 0)
			throw Error(kExitIoErr, path_ + ": write failed");
		return 1;
	}
	// Flushes and closes the log; throws when anything failed to reach it.
	void close_log()
	{
		std::fflush(out_);
		const bool err = std::ferror(out_) != 0;
		std::fclose(out_);
		out_ = nullptr;
		if (err)
			throw Error(kExitIoErr, path_ + ": write failed");
	}

      private:
	std::string iface_, path_;
	int fd_ = -1;
	FILE *out_ = nullptr;
};

class ReplaySource : public FrameSource
{
      public:
	ReplaySource(const std::string &path, double speed) : path_(path), speed_(speed)
	{
		in_ = fopen_user_input(path, false).release();
		mpcal_candump_reader_init(&r_, in_);
	}
	~ReplaySource() override
	{
		std::fclose(in_);
	}
	int next(mpcal_can_frame &f, double wait_s) override
	{
		if (!have_ && !read_one())
			return -1;
		// the log's own pace, speed times faster
		const double t = static_cast<double>(rec_.sec) + 1e-6 * rec_.usec;
		if (std::isnan(t0_)) {
			t0_ = t;
			w0_ = monotonic_s();
		}
		const double due = w0_ + (t - t0_) / speed_;
		const double now = monotonic_s();
		if (due > now) {
			const double s = std::min(due - now, wait_s);
			timespec ts{static_cast<time_t>(s),
			            static_cast<long>((s - std::floor(s)) * 1e9)};
			nanosleep(&ts, nullptr);
			if (due > now + wait_s)
				return 0;
		}
		f = rec_.frame;
		have_ = false;
		return 1;
	}

      private:
	bool read_one()
	{
		for (;;) {
			mpcal_candump_error err{};
			const int k = mpcal_candump_read(&r_, &rec_, &err);
			if (k == 1) {
				have_ = true;
				return true;
			}
			if (k == 0)
				return false;
			++damaged;
			last_damage = path_ + ":" + std::to_string(err.line) + ": " + err.reason +
			              " (line skipped)";
		}
	}

	std::string path_;
	double speed_;
	FILE *in_ = nullptr;
	mpcal_candump_reader r_{};
	mpcal_candump_record rec_{};
	bool have_ = false;
	double t0_ = NAN, w0_ = 0;
};

GuideOptions guide_options(CaptureArgs &a)
{
	GuideOptions g;
	g.detect = a.da.resolved();
	g.target_sigma = a.target_sigma;
	g.accel.model = parse_accel_model(a.model);
	g.accel.distinct_tol_deg = a.distinct_tol_deg;
	// adisd's stream is in g with the ADIS16350's nominal scales: the target and the
	// bias wander of the reported sigma are those mpcal fit takes for the log.
	g.target = gravity_in_unit(resolve_gravity(a.ia.gravity_options()).mps2, AccelUnit::G);
	g.accel.fit.g_scale = g.target;
	g.accel.fit.wander = adis16350_datasheet_noise(AccelUnit::G, GyroUnit::DPS).accel;
	return g;
}

int run_capture(CaptureArgs &a)
{
	if (a.replay.empty() == a.iface.empty())
		throw UsageError("capture: give --can IFACE (with -o LOG) or --replay LOG");
	if (!a.iface.empty() && a.output.empty())
		throw UsageError("capture: --can records to a candump log: give -o LOG");
	if (!a.replay.empty() && !a.output.empty())
		throw UsageError("capture: --replay reads a log; -o is for recording with --can");
	if (!(a.target_sigma > 0))
		throw UsageError("capture: --target-sigma must be > 0");
	GuideOptions go = guide_options(a);
	std::unique_ptr<FrameSource> src;
	SocketSource *sock = nullptr;
	std::string title;
	if (!a.replay.empty()) {
		src = std::make_unique<ReplaySource>(a.replay, a.speed);
		char b[64];
		std::snprintf(b, sizeof b, " at %gx", a.speed);
		title = "replay of " + a.replay + b;
	} else {
		auto s = std::make_unique<SocketSource>(a.iface, a.output);
		sock = s.get();
		src = std::move(s);
		title = a.iface + " -> " + a.output;
	}
	std::signal(SIGINT, on_signal);
	std::signal(SIGTERM, on_signal);
	// The readers' own path: a stream adisd already calibrated is taken back to
	// nominal from its raw words or refused, exactly as mpcal fit would later.
	Series meta;
	meta.source = a.replay.empty() ? a.iface : a.replay;
	meta.format = "candump";
	CaptureGuide guide(meta, go);
	CanSampleStream stream(a.node, false, false, meta, guide);
	CaptureView view(stdout, ::isatty(STDOUT_FILENO) == 1, title, unit_name(AccelUnit::G));
	CaptureCounters c;
	const double start = monotonic_s();
	size_t damaged_told = 0;
	while (!g_stop && !(a.duration > 0 && monotonic_s() - start >= a.duration)) {
		// every frame due within 50 ms, then the verdicts and the screen
		const double batch_end = monotonic_s() + 0.05;
		int k = 0;
		do {
			mpcal_can_frame f{};
			k = src->next(f, std::max(0.0, batch_end - monotonic_s()));
			if (k == 1) {
				++c.frames;
				if (stream.push(f) < 0)
					++c.decode_errors;
			}
		} while (k == 1 && monotonic_s() < batch_end && !g_stop);
		c.samples = stream.samples();
		c.calibrated_refused = stream.calibrated_refused();
		c.damaged_lines = src->damaged;
		if (src->damaged > damaged_told) {
			view.warn(src->last_damage);
			damaged_told = src->damaged;
		}
		c.elapsed_s = monotonic_s() - start;
		view.events(guide.update(), guide);
		view.frame(guide, c);
		if (k < 0)
			break; // the end of the replayed log
	}
	// What the interface already received when the capture was told to stop is still
	// logged and judged, so no frame the kernel took is lost from the recording; a
	// further signal ends this as well.
	if (sock) {
		const std::sig_atomic_t stops = g_stop;
		mpcal_can_frame f{};
		while (g_stop == stops && src->next(f, 0.0) == 1) {
			++c.frames;
			if (stream.push(f) < 0)
				++c.decode_errors;
		}
		c.samples = stream.samples();
		view.events(guide.update(), guide);
	}
	// The log ends here: the run still held closes as the fit of the log will see it.
	try {
		stream.finish(meta.source);
		view.events(guide.finish(), guide);
	} catch (const InputError &e) {
		view.warn(e.what());
	}
	c.samples = stream.samples();
	c.elapsed_s = monotonic_s() - start;
	view.finish(guide, c);
	if (sock) {
		sock->close_log();
		std::cerr << "mpcal: captured " << c.frames << " frames -> " << a.output << "\n";
	}
	if (stream.calibrated_refused())
		std::cerr
		    << "mpcal: warning: " << stream.calibrated_refused()
		    << " samples calibrated by adisd were refused (record with its calibration "
		       "off to fit)\n";
	if (src->damaged)
		std::cerr << "mpcal: warning: " << src->damaged
		          << " damaged log lines skipped, the last " << src->last_damage << "\n";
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
	    "capture", "Record adisd's CAN stream as a candump log, guiding the poses");
	c->description(
	    "Listens on a SocketCAN interface (classic and FD frames) and writes every frame\n"
	    "to the -o log in can-utils candump -l format, or replays a candump log at\n"
	    "--speed times its pace (a rehearsal without CAN). adisd's samples go through\n"
	    "the pose detector and the fit of mpcal fit as they come: each still run is\n"
	    "accepted, a repeat of an orientation already held, or rejected with the reason;\n"
	    "the guide shows the sigma each accelerometer parameter would have if the\n"
	    "session ended now, the orientation to add next, and 'done' once every sigma is\n"
	    "below --target-sigma. On a terminal it draws a screen with the countdown of the\n"
	    "pose being held and a map of the orientations; otherwise one line per event.\n"
	    "Stops on Ctrl-C / SIGTERM, after --duration seconds or at the end of the replay.");
	if (!cmds.wants("capture"))
		return;
	c->add_option("--can", a->iface, "SocketCAN interface, e.g. can0");
	c->add_option("-o,--output", a->output, "candump log to write (with --can)");
	c->add_option("--replay", a->replay, "candump log to replay instead of --can");
	c->add_option("--speed", a->speed, "Replay at this many times the log's pace")
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option("--duration", a->duration, "Stop after S seconds (0 = until interrupted)")
	    ->check(CLI::NonNegativeNumber);
	c->add_option("--can-node", a->node, "adisd node id")
	    ->capture_default_str()
	    ->check(CLI::Range(1, 63));
	c->add_option("--target-sigma", a->target_sigma,
	              "Done when every accelerometer parameter's sigma is below this, "
	              "g-equivalent: bias / gravity, scale factor, angle in rad (1e-3: 1 mg, "
	              "0.1 %, 1 mrad)")
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	c->add_option("--model", a->model,
	              "Accelerometer model of the fit: eq10 (nine parameters) or bias-scale "
	              "(six, the angles held at zero)")
	    ->capture_default_str();
	c->add_option("--distinct-tol", a->distinct_tol_deg,
	              "A pose within this many degrees of an earlier one is a repeat (no new "
	              "orientation)")
	    ->capture_default_str()
	    ->check(CLI::PositiveNumber);
	add_gravity_options(c, a->ia);
	add_detect_options(c, a->da);
	c->callback([a, &cmds] { cmds.run = [a] { return run_capture(*a); }; });
}

} // namespace mpcal
