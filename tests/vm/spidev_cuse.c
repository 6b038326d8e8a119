/* spidev_cuse: a userspace /dev/spidevB.C (CUSE) whose chip is the ADIS16350
 * emulator, and whose data-ready output drives gpio-sim lines, so that adisd
 * runs unmodified in the test VM against real spidev ioctls and real GPIO
 * edge events.
 *
 * Time: the emulator's board time is the VM's CLOCK_MONOTONIC since this
 * server started (its power-on). Within one SPI_IOC_MESSAGE the frame times
 * are those the Linux SPI core would produce for the requested transfers:
 * 16 clocks at speed_hz per word, delay_usecs with CS still low after each
 * transfer, CS high for the core's default 10 us on cs_change, CS high at the
 * end of the message. So the emulator judges the driver's requested timing
 * (stall and period limits), not the speed of the VM.
 *
 * One thread: a poll loop over the CUSE channel, a timerfd (the next
 * data-ready edge, absolute CLOCK_MONOTONIC) and a signalfd, so every
 * emulator call happens in time order without locks.
 *
 * Signals: SIGTERM/SIGINT stop (statistics to stderr and --stats),
 * SIGUSR1 cuts the data-ready wire (lines held low), SIGUSR2 reconnects it.
 *
 * Why one file of some 780 lines: it is one device, served by one thread over
 * one state (struct server: the emulator, the board clock, the wired lines,
 * the replies whose bus time is not over yet). The spidev ioctls, the
 * data-ready lines and the poll loop each read and advance all of it in time
 * order; in one file that state stays private to the program's only module
 * instead of becoming a global shared through a header.
 */
#define FUSE_USE_VERSION 31

#include <cuse_lowlevel.h>
#include <errno.h>
#include <fcntl.h>
#include <fuse_lowlevel.h>
#include <inttypes.h>
#include <linux/spi/spidev.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/signalfd.h>
#include <sys/timerfd.h>
#include <time.h>
#include <unistd.h>

#include "mpcal/adis16350_emu.h"

/* The Linux SPI core's CS-high time on cs_change when the transfer sets no
 * cs_change_delay (_spi_transfer_cs_change_delay, drivers/spi/spi.c). */
#define KERNEL_CS_CHANGE_DELAY_NS 10000u
/* spidev's default bufsiz module parameter: a message moves at most this. */
#define SPIDEV_BUFSIZ 4096u
#define MAX_XFERS     256u
/* While a data-ready pulse is active, how often to look for its end after the
 * first look. The data sheet gives no pulse width; the emulator decides it. */
#define PULSE_POLL_NS 250000u

struct line {
	int fd;                    /* gpio-sim sim_gpioL/pull, or -1 when that DIO is not wired */
	int level;                 /* what we last wrote */
	int dio;                   /* 1 or 2 */
	bool forced;               /* a late edge was delivered; released when the pulse ends */
	uint64_t release_check_ns; /* next look for the end of the active pulse */
};

/* SPI_IOC_MESSAGE replies held until their bus time is over. */
#define MAX_PENDING 4u
struct pending {
	fuse_req_t req;
	uint64_t due_ns; /* board time of the message's last CS rise */
	int rc;
	size_t rx_len;
	uint8_t rx[SPIDEV_BUFSIZ];
};

struct server {
	struct adis_emu *emu;
	uint64_t t0_ns;       /* CLOCK_MONOTONIC at power-on */
	uint64_t last_emu_ns; /* every emulator call uses a time >= this */
	struct line lines[2];
	bool wire_cut;
	int timer_fd;
	int reply_fd;
	struct pending pending[MAX_PENDING];
	unsigned pending_head, n_pending;
	uint64_t replies_unpaced;
	/* spidev state */
	uint32_t mode;
	uint8_t bits;
	uint32_t max_speed_hz;
	int opens;
	/* counters */
	uint64_t messages, frames, bytes, mode_errors, bad_requests;
	uint64_t edges, wakeups;
	uint64_t edge_late_max_ns, edge_late_sum_ns, edges_late_1ms, edges_lost;
	uint64_t pending_edge_ns; /* the active edge the timer is armed for, 0 = none */
	bool verbose;
};

static struct server srv;

static uint64_t mono_ns(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (uint64_t)ts.tv_sec * 1000000000u + (uint64_t)ts.tv_nsec;
}

/* Board time now, never earlier than a time already handed to the emulator. */
static uint64_t emu_now(void)
{
	uint64_t t = mono_ns() - srv.t0_ns;
	if (t < srv.last_emu_ns)
		t = srv.last_emu_ns;
	srv.last_emu_ns = t;
	return t;
}

static void logmsg(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static void logmsg(const char *fmt, ...)
{
	va_list ap;
	va_start(ap, fmt);
	fputs("spidev_cuse: ", stderr);
	vfprintf(stderr, fmt, ap);
	fputc('\n', stderr);
	va_end(ap);
}

static void line_write(struct line *l, int level)
{
	if (l->fd < 0 || l->level == level)
		return;
	const char *v = level ? "pull-up" : "pull-down";
	if (pwrite(l->fd, v, strlen(v), 0) < 0)
		logmsg("writing DIO%d pull: %s", l->dio, strerror(errno));
	l->level = level;
}

/* Arms timerfd fd for board time t_ns (absolute CLOCK_MONOTONIC); a time in
 * the past fires at once. */
static void arm(int fd, uint64_t t_ns)
{
	uint64_t abs_ns = t_ns + srv.t0_ns;
	struct itimerspec its = {{0, 0},
	                         {(time_t)(abs_ns / 1000000000u), (long)(abs_ns % 1000000000u)}};
	if (its.it_value.tv_sec == 0 && its.it_value.tv_nsec == 0)
		its.it_value.tv_nsec = 1; /* zero would disarm */
	if (timerfd_settime(fd, TFD_TIMER_ABSTIME, &its, NULL) < 0)
		logmsg("timerfd_settime: %s", strerror(errno));
}

/* Half the current sample period [DS: SMPL_PRD, Table 31]. */
static uint64_t half_period_ns(void)
{
	uint16_t sp = adis_emu_peek_reg(srv.emu, ADIS_REG_SMPL_PRD);
	double tb = (sp & ADIS_SMPL_PRD_SLOW_TB) ? ADIS_TB_SLOW_S : ADIS_TB_FAST_S;
	return (uint64_t)(0.5e9 * tb * (double)((sp & ADIS_SMPL_PRD_NS_MASK) + 1u));
}

/* Bring the wired lines to the levels the sensor drives at board time t and
 * arm the timer for the next change.
 *
 * The VM can wake us late (TCG: typically 0.2-1 ms, at worst several ms),
 * possibly after a short pulse has already ended. A due active edge is
 * therefore always delivered as an edge on the line, late but not lost; only
 * edges overtaken by the next one are lost, and those are counted
 * (edges_lost) because they are the harness's fault, not the sensor's. */
static void drdy_update(void)
{
	uint64_t t = emu_now();
	uint64_t wake = UINT64_MAX;
	srv.wakeups++;
	uint16_t msc = adis_emu_peek_reg(srv.emu, ADIS_REG_MSC_CTRL);
	int drdy_dio = (msc & ADIS_MSC_DRDY_ENABLE) ? ((msc & ADIS_MSC_DRDY_DIO2) ? 2 : 1) : 0;
	int active = (msc & ADIS_MSC_DRDY_ACTIVE_HIGH) ? 1 : 0;
	bool edge_due = !srv.wire_cut && srv.pending_edge_ns && t >= srv.pending_edge_ns;
	if (edge_due) {
		uint64_t late = t - srv.pending_edge_ns, e2 = srv.pending_edge_ns, nx;
		srv.edge_late_sum_ns += late;
		if (late > srv.edge_late_max_ns)
			srv.edge_late_max_ns = late;
		if (late > 1000000u)
			srv.edges_late_1ms++;
		while (adis_emu_drdy_next_edge(srv.emu, e2, &nx) == 0 && nx <= t) {
			srv.edges_lost++;
			e2 = nx;
		}
	}
	for (int i = 0; i < 2; i++) {
		struct line *l = &srv.lines[i];
		if (l->fd < 0)
			continue;
		int lv = srv.wire_cut ? 0 : adis_emu_dio_level(srv.emu, l->dio, t);
		if (lv < 0)
			lv = 0;
		if (edge_due && l->dio == drdy_dio) {
			if (l->level == active)
				line_write(l, !active); /* the previous pulse's end, missed */
			line_write(l, active);
			srv.edges++;
			l->forced = true;
		} else if (l->forced && lv == active) {
			/* hold the delivered pulse until the sensor's own pulse ends */
		} else {
			l->forced = false;
			line_write(l, lv);
		}
		if (!srv.wire_cut && l->level == active && l->dio == drdy_dio) {
			/* First look for the pulse's end half a sample period after the
			 * edge (each wake-up costs the slow guest CPU time), then poll. */
			if (edge_due)
				l->release_check_ns = t + half_period_ns();
			else if (t >= l->release_check_ns)
				l->release_check_ns = t + PULSE_POLL_NS;
			if (l->release_check_ns < wake)
				wake = l->release_check_ns;
		}
	}
	uint64_t edge;
	srv.pending_edge_ns = 0;
	if (!srv.wire_cut && adis_emu_drdy_next_edge(srv.emu, t, &edge) == 0) {
		srv.pending_edge_ns = edge;
		if (edge < wake)
			wake = edge;
	}
	if (wake != UINT64_MAX) {
		arm(srv.timer_fd, wake);
	} else {
		struct itimerspec off = {{0, 0}, {0, 0}};
		timerfd_settime(srv.timer_fd, TFD_TIMER_ABSTIME, &off, NULL);
	}
}

static void sd_open(fuse_req_t req, struct fuse_file_info *fi)
{
	srv.opens++;
	fuse_reply_open(req, fi);
}

static void sd_release(fuse_req_t req, struct fuse_file_info *fi)
{
	(void)fi;
	srv.opens--;
	fuse_reply_err(req, 0);
}

/* Runs one message through the emulator: the frame times the SPI core would
 * produce (see the file comment). tx is the concatenated tx data of the
 * transfers that have a tx_buf; rx receives the concatenated rx data of those
 * that have an rx_buf. */
static int run_message(const struct spi_ioc_transfer *x, unsigned n, const uint8_t *tx, uint8_t *rx)
{
	uint64_t t = emu_now();
	uint32_t total = 0;
	srv.messages++;
	bool mode_ok =
	    (srv.mode & (SPI_CPOL | SPI_CPHA)) == SPI_MODE_3 && !(srv.mode & SPI_LSB_FIRST);
	if (!mode_ok && srv.mode_errors++ == 0)
		logmsg("SPI mode 0x%x is not mode 3 MSB first: the ADIS16350 reads garbage "
		       "(answered with all ones)",
		       (unsigned)srv.mode);
	/* Words inside one CS-low period (no cs_change between transfers, or
	 * several words in one transfer) follow each other with no CS-high time:
	 * the emulator sees a zero stall and answers corrupt, as a real part
	 * would misread them. */
	for (unsigned i = 0; i < n; i++) {
		uint32_t len = x[i].len;
		uint8_t bpw = x[i].bits_per_word ? x[i].bits_per_word : srv.bits;
		uint32_t hz = x[i].speed_hz ? x[i].speed_hz : srv.max_speed_hz;
		if ((bpw != 8 && bpw != 16) || hz == 0 || len % 2 != 0)
			return -EINVAL;
		uint64_t word_ns = (16u * 1000000000ull + hz - 1u) / hz;
		for (uint32_t b = 0; b < len; b += 2) {
			uint16_t mosi = 0;
			if (x[i].tx_buf) {
				mosi = bpw == 8 ? (uint16_t)((tx[0] << 8) | tx[1])
				                : (uint16_t)(tx[0] | (tx[1] << 8)); /* CPU order */
				tx += 2;
			}
			uint64_t cs_fall = t;
			t += word_ns;
			if (b + 2 >= len) /* delay_usecs: after the transfer, CS still low */
				t += (uint64_t)x[i].delay_usecs * 1000u;
			else
				t += (uint64_t)x[i].word_delay_usecs * 1000u;
			uint16_t miso = 0xFFFFu;
			if (mode_ok)
				miso = adis_emu_frame(srv.emu, cs_fall, t, hz, mosi);
			srv.frames++;
			if (x[i].rx_buf) {
				if (bpw == 8) {
					rx[0] = (uint8_t)(miso >> 8);
					rx[1] = (uint8_t)(miso & 0xFFu);
				} else {
					rx[0] = (uint8_t)(miso & 0xFFu);
					rx[1] = (uint8_t)(miso >> 8);
				}
				rx += 2;
			}
		}
		total += len;
		/* CS goes high after a cs_change transfer (for the core's default
		 * delay) and at the end of the message. A cs_change on the last
		 * transfer (keep CS low across messages) is not modelled: CS rises. */
		if (i + 1 < n && x[i].cs_change)
			t += KERNEL_CS_CHANGE_DELAY_NS;
	}
	srv.last_emu_ns = t;
	srv.bytes += total;
	/* The message may have changed MSC_CTRL (data-ready on/off, line, polarity). */
	drdy_update();
	return (int)total;
}

static void spi_message(fuse_req_t req, void *arg, unsigned n, const void *in_buf, size_t in_sz,
                        size_t out_sz)
{
	size_t xsz = n * sizeof(struct spi_ioc_transfer);
	if (n == 0 || n > MAX_XFERS) {
		fuse_reply_err(req, EINVAL);
		return;
	}
	if (in_sz < xsz) {
		struct iovec iov = {arg, xsz};
		fuse_reply_ioctl_retry(req, &iov, 1, NULL, 0);
		return;
	}
	struct spi_ioc_transfer x[MAX_XFERS];
	memcpy(x, in_buf, xsz);
	struct iovec in_iov[MAX_XFERS + 1], out_iov[MAX_XFERS];
	size_t n_in = 1, n_out = 0, need_in = xsz, need_out = 0;
	uint32_t total = 0;
	in_iov[0] = (struct iovec){arg, xsz};
	for (unsigned i = 0; i < n; i++) {
		total += x[i].len;
		if (x[i].tx_buf && x[i].len) {
			in_iov[n_in++] = (struct iovec){(void *)(uintptr_t)x[i].tx_buf, x[i].len};
			need_in += x[i].len;
		}
		if (x[i].rx_buf && x[i].len) {
			out_iov[n_out++] = (struct iovec){(void *)(uintptr_t)x[i].rx_buf, x[i].len};
			need_out += x[i].len;
		}
	}
	if (total > SPIDEV_BUFSIZ) {
		fuse_reply_err(req, EMSGSIZE);
		return;
	}
	if (in_sz < need_in || out_sz < need_out) {
		fuse_reply_ioctl_retry(req, in_iov, n_in, out_iov, n_out);
		return;
	}
	/* A real controller returns when the bus is done: the reply waits for
	 * the message's last CS rise, so the client sees the bus time and cannot
	 * start its next message before the bus is free. */
	struct pending *pd = NULL;
	if (srv.n_pending < MAX_PENDING)
		pd = &srv.pending[(srv.pending_head + srv.n_pending) % MAX_PENDING];
	static uint8_t rx_now[SPIDEV_BUFSIZ];
	uint8_t *rx = pd ? pd->rx : rx_now;
	int rc = run_message(x, n, (const uint8_t *)in_buf + xsz, rx);
	if (rc < 0) {
		srv.bad_requests++;
		fuse_reply_err(req, -rc);
		return;
	}
	if (!pd) {
		srv.replies_unpaced++;
		fuse_reply_ioctl(req, rc, rx, need_out);
		return;
	}
	pd->req = req;
	pd->rc = rc;
	pd->rx_len = need_out;
	pd->due_ns = srv.last_emu_ns;
	if (srv.n_pending++ == 0)
		arm(srv.reply_fd, pd->due_ns);
}

/* Sends the replies whose bus time is over. */
static void reply_due(void)
{
	uint64_t t = mono_ns() - srv.t0_ns;
	while (srv.n_pending) {
		struct pending *pd = &srv.pending[srv.pending_head];
		if (pd->due_ns > t) {
			arm(srv.reply_fd, pd->due_ns);
			return;
		}
		fuse_reply_ioctl(pd->req, pd->rc, pd->rx, pd->rx_len);
		srv.pending_head = (srv.pending_head + 1) % MAX_PENDING;
		srv.n_pending--;
	}
}

/* A simple spidev ioctl: read (copy `size` bytes of *val out) or write (in). */
static void simple(fuse_req_t req, void *arg, bool write, size_t size, const void *val,
                   const void *in_buf, size_t in_sz, size_t out_sz, int (*apply)(const void *))
{
	struct iovec iov = {arg, size};
	if (write) {
		if (in_sz < size) {
			fuse_reply_ioctl_retry(req, &iov, 1, NULL, 0);
			return;
		}
		int rc = apply(in_buf);
		if (rc)
			fuse_reply_err(req, -rc);
		else
			fuse_reply_ioctl(req, 0, NULL, 0);
	} else {
		if (out_sz < size) {
			fuse_reply_ioctl_retry(req, NULL, 0, &iov, 1);
			return;
		}
		fuse_reply_ioctl(req, 0, val, size);
	}
}

/* What spidev itself accepts (drivers/spi/spidev.c, spi_setup). */
static int set_mode8(const void *p)
{
	uint8_t m = *(const uint8_t *)p;
	srv.mode = (srv.mode & ~0xFFu) | m;
	return 0;
}
static int set_mode32(const void *p)
{
	uint32_t m;
	memcpy(&m, p, sizeof m);
	if (m & ~(uint32_t)SPI_MODE_USER_MASK)
		return -EINVAL;
	srv.mode = m;
	return 0;
}
static int set_lsb(const void *p)
{
	if (*(const uint8_t *)p)
		srv.mode |= SPI_LSB_FIRST;
	else
		srv.mode &= ~(uint32_t)SPI_LSB_FIRST;
	return 0;
}
static int set_bits(const void *p)
{
	uint8_t b = *(const uint8_t *)p;
	if (b == 0)
		b = 8;
	if (b != 8 && b != 16) /* the emulated controller's bits_per_word_mask */
		return -EINVAL;
	srv.bits = b;
	return 0;
}
static int set_speed(const void *p)
{
	uint32_t s;
	memcpy(&s, p, sizeof s);
	if (s == 0)
		return -EINVAL;
	srv.max_speed_hz = s;
	return 0;
}

static uint32_t get_mode8(void)
{
	return srv.mode & 0xFFu;
}
static uint32_t get_mode32(void)
{
	return srv.mode;
}
static uint32_t get_lsb(void)
{
	return (srv.mode & SPI_LSB_FIRST) ? 1 : 0;
}
static uint32_t get_bits(void)
{
	return srv.bits;
}
static uint32_t get_speed(void)
{
	return srv.max_speed_hz;
}

/* The settings spidev keeps per device: each has a read and a write ioctl of
 * one value of `size` bytes. */
struct setting {
	unsigned rd, wr;
	size_t size;
	uint32_t (*get)(void);
	int (*set)(const void *);
};
static const struct setting settings[] = {
    {SPI_IOC_RD_MODE, SPI_IOC_WR_MODE, 1, get_mode8, set_mode8},
    {SPI_IOC_RD_MODE32, SPI_IOC_WR_MODE32, 4, get_mode32, set_mode32},
    {SPI_IOC_RD_LSB_FIRST, SPI_IOC_WR_LSB_FIRST, 1, get_lsb, set_lsb},
    {SPI_IOC_RD_BITS_PER_WORD, SPI_IOC_WR_BITS_PER_WORD, 1, get_bits, set_bits},
    {SPI_IOC_RD_MAX_SPEED_HZ, SPI_IOC_WR_MAX_SPEED_HZ, 4, get_speed, set_speed},
};

static void sd_ioctl(fuse_req_t req, int cmd, void *arg, struct fuse_file_info *fi, unsigned flags,
                     const void *in_buf, size_t in_sz, size_t out_sz)
{
	(void)fi;
	(void)flags;
	unsigned c = (unsigned)cmd;
	if (_IOC_TYPE(c) == SPI_IOC_MAGIC && _IOC_NR(c) == 0 && _IOC_DIR(c) == _IOC_WRITE) {
		unsigned size = _IOC_SIZE(c);
		if (size % sizeof(struct spi_ioc_transfer)) {
			fuse_reply_err(req, EINVAL);
			return;
		}
		spi_message(req, arg, size / (unsigned)sizeof(struct spi_ioc_transfer), in_buf,
		            in_sz, out_sz);
		return;
	}
	for (size_t i = 0; i < sizeof settings / sizeof settings[0]; i++) {
		const struct setting *st = &settings[i];
		if (c != st->rd && c != st->wr)
			continue;
		const uint32_t v32 = st->get();
		const uint8_t v8 = (uint8_t)v32;
		simple(req, arg, c == st->wr, st->size, st->size == 1 ? (const void *)&v8 : &v32,
		       in_buf, in_sz, out_sz, st->set);
		return;
	}
	srv.bad_requests++;
	fuse_reply_err(req, ENOTTY);
}

/* spidev's read()/write() are half-duplex transfers; the ADIS16350 needs
 * full duplex and adisd never uses them, so they are refused clearly. */
static void sd_read(fuse_req_t req, size_t size, off_t off, struct fuse_file_info *fi)
{
	(void)size;
	(void)off;
	(void)fi;
	fuse_reply_err(req, EOPNOTSUPP);
}
static void sd_write(fuse_req_t req, const char *buf, size_t size, off_t off,
                     struct fuse_file_info *fi)
{
	(void)buf;
	(void)size;
	(void)off;
	(void)fi;
	fuse_reply_err(req, EOPNOTSUPP);
}

static const struct cuse_lowlevel_ops ops = {
    .open = sd_open,
    .release = sd_release,
    .read = sd_read,
    .write = sd_write,
    .ioctl = sd_ioctl,
};

static void print_stats(FILE *f)
{
	struct adis_emu_stats s;
	adis_emu_get_stats(srv.emu, &s);
	double mean_late = srv.edges ? (double)srv.edge_late_sum_ns / (double)srv.edges / 1e3 : 0.0;
	fprintf(f,
	        "uptime_s=%.3f messages=%" PRIu64 " frames=%" PRIu64 " bytes=%" PRIu64
	        " mode_errors=%" PRIu64 " bad_requests=%" PRIu64 " replies_unpaced=%" PRIu64 "\n"
	        "drdy_edges=%" PRIu64 " wakeups=%" PRIu64 " edge_late_mean_us=%.1f"
	        " edge_late_max_us=%.1f edges_late_over_1ms=%" PRIu64 " edges_lost=%" PRIu64 "\n"
	        "emu_frames=%" PRIu64 " emu_reads=%" PRIu64 " emu_writes=%" PRIu64
	        " emu_ignored=%" PRIu64 " emu_timing_violations=%" PRIu64 " (stall=%" PRIu64
	        " period=%" PRIu64 " sclk=%" PRIu64 ") emu_samples=%" PRIu64
	        " emu_samples_unread=%" PRIu64 " emu_drdy_pulses=%" PRIu64 " emu_commands=%" PRIu64
	        "\n",
	        (double)(mono_ns() - srv.t0_ns) / 1e9, srv.messages, srv.frames, srv.bytes,
	        srv.mode_errors, srv.bad_requests, srv.replies_unpaced, srv.edges, srv.wakeups,
	        mean_late, (double)srv.edge_late_max_ns / 1e3, srv.edges_late_1ms, srv.edges_lost,
	        s.frames, s.reads, s.writes, s.frames_ignored, s.timing_violations,
	        s.stall_violations, s.period_violations, s.sclk_violations, s.samples,
	        s.samples_unread, s.drdy_pulses, s.commands);
}

static void usage(FILE *f)
{
	fprintf(f, "usage: spidev_cuse --scenario FILE [--seed N] [--devname spidev0.0]\n"
	           "                   [--dio1 PULL_PATH] [--dio2 PULL_PATH] [--stats FILE]\n"
	           "                   [--truth FILE] [--rt-priority N] [--verbose]\n"
	           "Provides /dev/DEVNAME (CUSE) backed by the ADIS16350 emulator; DIOn drives\n"
	           "the gpio-sim line whose sysfs 'pull' attribute is PULL_PATH.\n");
}

static int open_line(struct line *l, int dio, const char *path)
{
	l->dio = dio;
	l->level = -1;
	l->fd = -1;
	if (!path)
		return 0;
	l->fd = open(path, O_WRONLY | O_CLOEXEC);
	if (l->fd < 0) {
		logmsg("cannot open %s: %s", path, strerror(errno));
		return -1;
	}
	line_write(l, 0);
	return 0;
}

int main(int argc, char **argv)
{
	const char *scenario = NULL, *devname = "spidev0.0", *dio_path[2] = {NULL, NULL};
	const char *stats_path = NULL, *truth_path = NULL;
	uint64_t seed = 1;
	int rt_prio = 0;
	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		const char *v = i + 1 < argc ? argv[i + 1] : NULL;
		if (!strcmp(a, "--help")) {
			usage(stdout);
			return 0;
		} else if (!strcmp(a, "--verbose")) {
			srv.verbose = true;
			continue;
		}
		if (!v) {
			usage(stderr);
			return 2;
		}
		i++;
		if (!strcmp(a, "--scenario"))
			scenario = v;
		else if (!strcmp(a, "--seed"))
			seed = strtoull(v, NULL, 0);
		else if (!strcmp(a, "--devname"))
			devname = v;
		else if (!strcmp(a, "--dio1"))
			dio_path[0] = v;
		else if (!strcmp(a, "--dio2"))
			dio_path[1] = v;
		else if (!strcmp(a, "--stats"))
			stats_path = v;
		else if (!strcmp(a, "--truth"))
			truth_path = v;
		else if (!strcmp(a, "--rt-priority"))
			rt_prio = atoi(v);
		else {
			usage(stderr);
			return 2;
		}
	}
	if (!scenario) {
		usage(stderr);
		return 2;
	}
	/* The server stands in for hardware: with a real-time priority no other
	 * process of the guest delays a data-ready edge. */
	if (rt_prio > 0) {
		struct sched_param sp = {.sched_priority = rt_prio};
		if (sched_setscheduler(0, SCHED_FIFO, &sp) < 0) {
			logmsg("SCHED_FIFO %d: %s", rt_prio, strerror(errno));
			return 1;
		}
	}
	char err[256];
	struct adis_emu_scenario *sc = NULL;
	if (adis_emu_scenario_load(scenario, &sc, err, sizeof err) < 0) {
		logmsg("%s", err);
		return 1;
	}
	srv.emu = adis_emu_create(sc, seed);
	if (!srv.emu) {
		logmsg("cannot create the emulator");
		return 1;
	}
	if (truth_path && adis_emu_scenario_write_truth(sc, truth_path, err, sizeof err) < 0) {
		logmsg("%s", err);
		return 1;
	}
	if (open_line(&srv.lines[0], 1, dio_path[0]) < 0 ||
	    open_line(&srv.lines[1], 2, dio_path[1]) < 0)
		return 1;
	srv.mode = SPI_MODE_0; /* spidev's power-on defaults */
	srv.bits = 8;
	srv.max_speed_hz = 500000;

	sigset_t sigs;
	sigemptyset(&sigs);
	sigaddset(&sigs, SIGTERM);
	sigaddset(&sigs, SIGINT);
	sigaddset(&sigs, SIGUSR1);
	sigaddset(&sigs, SIGUSR2);
	sigprocmask(SIG_BLOCK, &sigs, NULL);
	int sig_fd = signalfd(-1, &sigs, SFD_CLOEXEC);
	srv.timer_fd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC);
	srv.reply_fd = timerfd_create(CLOCK_MONOTONIC, TFD_CLOEXEC);
	if (sig_fd < 0 || srv.timer_fd < 0 || srv.reply_fd < 0) {
		logmsg("signalfd/timerfd: %s", strerror(errno));
		return 1;
	}

	char dev_arg[128];
	snprintf(dev_arg, sizeof dev_arg, "DEVNAME=%s", devname);
	const char *dev_info[] = {dev_arg};
	struct cuse_info ci = {0};
	ci.dev_info_argc = 1;
	ci.dev_info_argv = dev_info;
	ci.flags = CUSE_UNRESTRICTED_IOCTL;
	char *fargv[] = {argv[0], "-f", "-s", NULL};
	int mt = 0;
	struct fuse_session *se = cuse_lowlevel_setup(3, fargv, &ci, &ops, &mt, NULL);
	if (!se) {
		logmsg("cuse_lowlevel_setup failed (is the cuse module loaded?)");
		return 1;
	}
	/* Power-on is now: the device exists from here on. */
	srv.t0_ns = mono_ns();
	srv.last_emu_ns = 0;
	drdy_update();
	logmsg("/dev/%s up, scenario %s, seed %" PRIu64, devname, scenario, seed);

	struct fuse_buf fbuf = {0};
	struct pollfd pfd[4] = {{fuse_session_fd(se), POLLIN, 0},
	                        {srv.timer_fd, POLLIN, 0},
	                        {sig_fd, POLLIN, 0},
	                        {srv.reply_fd, POLLIN, 0}};
	int status = 0;
	bool run = true;
	while (run && !fuse_session_exited(se)) {
		if (poll(pfd, 4, -1) < 0) {
			if (errno == EINTR)
				continue;
			logmsg("poll: %s", strerror(errno));
			status = 1;
			break;
		}
		if (pfd[2].revents & POLLIN) {
			struct signalfd_siginfo si;
			if (read(sig_fd, &si, sizeof si) == (ssize_t)sizeof si) {
				if (si.ssi_signo == SIGUSR1 || si.ssi_signo == SIGUSR2) {
					srv.wire_cut = si.ssi_signo == SIGUSR1;
					logmsg("data-ready wire %s",
					       srv.wire_cut ? "cut" : "reconnected");
					drdy_update();
				} else {
					run = false;
				}
			}
		}
		if (pfd[3].revents & POLLIN) {
			uint64_t n;
			if (read(srv.reply_fd, &n, sizeof n) == (ssize_t)sizeof n)
				reply_due();
		}
		if (pfd[1].revents & POLLIN) {
			uint64_t n;
			if (read(srv.timer_fd, &n, sizeof n) == (ssize_t)sizeof n)
				drdy_update();
		}
		if (pfd[0].revents & (POLLIN | POLLERR | POLLHUP)) {
			int rc = fuse_session_receive_buf(se, &fbuf);
			if (rc == -EINTR || rc == -EAGAIN)
				continue;
			if (rc <= 0) {
				if (rc < 0) {
					logmsg("CUSE channel: %s", strerror(-rc));
					status = 1;
				}
				break;
			}
			fuse_session_process_buf(se, &fbuf);
		}
	}
	free(fbuf.mem);
	print_stats(stderr);
	if (stats_path) {
		FILE *f = fopen(stats_path, "w");
		if (f) {
			print_stats(f);
			fclose(f);
		}
	}
	cuse_lowlevel_teardown(se);
	adis_emu_destroy(srv.emu);
	adis_emu_scenario_free(sc);
	return status;
}
