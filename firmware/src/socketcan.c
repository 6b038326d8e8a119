/* SocketCAN raw backend (see adisd/can_sink.h). The socket is non-blocking and
 * has an empty receive filter: adisd only sends, and a blocked write must never
 * stall the sample loop. */
#include <errno.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <stdio.h>
#include <string.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include "adisd/can_sink.h"

size_t adisd_socketcan_encode(const struct mpcal_can_frame *f, void *buf)
{
	uint32_t id = f->id;
	if (f->flags & MPCAL_CANF_EFF)
		id = (id & CAN_EFF_MASK) | CAN_EFF_FLAG;
	else
		id &= CAN_SFF_MASK;
	if (f->flags & MPCAL_CANF_FD) {
		struct canfd_frame *k = buf;
		memset(k, 0, sizeof(*k));
		k->can_id = id;
		k->len = f->len > CANFD_MAX_DLEN ? CANFD_MAX_DLEN : f->len;
		k->flags = (uint8_t)(((f->flags & MPCAL_CANF_BRS) ? CANFD_BRS : 0) |
		                     ((f->flags & MPCAL_CANF_ESI) ? CANFD_ESI : 0));
		memcpy(k->data, f->data, k->len);
		return CANFD_MTU;
	}
	struct can_frame *k = buf;
	memset(k, 0, sizeof(*k));
	if (f->flags & MPCAL_CANF_RTR)
		id |= CAN_RTR_FLAG;
	k->can_id = id;
	k->len = f->len > CAN_MAX_DLEN ? CAN_MAX_DLEN : f->len;
	if (k->len == CAN_MAX_DLEN && f->len8_dlc > CAN_MAX_DLEN)
		k->len8_dlc = f->len8_dlc;
	memcpy(k->data, f->data, k->len);
	return CAN_MTU;
}

static int sc_send(void *ctx, const struct mpcal_can_frame *f, int64_t t_ns)
{
	(void)t_ns;
	struct adisd_socketcan *s = ctx;
	union {
		struct can_frame c;
		struct canfd_frame fd;
	} k;
	if ((f->flags & MPCAL_CANF_FD) && !s->fd_frames) {
		s->stats.errors++;
		s->stats.last_errno = EMSGSIZE;
		return -EMSGSIZE;
	}
	size_t n = adisd_socketcan_encode(f, &k);
	for (;;) {
		ssize_t w = write(s->fd, &k, n);
		if (w == (ssize_t)n) {
			s->stats.sent++;
			return 0;
		}
		if (w < 0 && errno == EINTR)
			continue;
		int e = w < 0 ? errno : EIO;
		s->stats.last_errno = e;
		if (e == ENOBUFS || e == EAGAIN) {
			s->stats.dropped++;
			return -ENOBUFS;
		}
		s->stats.errors++;
		return -e;
	}
}

static int sc_flush(void *ctx)
{
	(void)ctx;
	return 0;
}

static void sc_close(void *ctx)
{
	struct adisd_socketcan *s = ctx;
	if (s->fd >= 0)
		close(s->fd);
	s->fd = -1;
}

static const struct adisd_can_sink_ops sc_ops = {sc_send, sc_flush, sc_close};

int adisd_socketcan_open(struct adisd_socketcan *s, const char *iface, bool want_fd,
                         struct adisd_can_sink *out, char *err, size_t errlen)
{
	memset(s, 0, sizeof(*s));
	s->fd = -1;
	if (strlen(iface) >= sizeof(s->iface)) {
		snprintf(err, errlen, "CAN interface name \"%.32s...\" is too long", iface);
		return -EINVAL;
	}
	snprintf(s->iface, sizeof(s->iface), "%s", iface);
	int fd = socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
	if (fd < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot open a CAN socket: %s%s", strerror(e),
		         e == EAFNOSUPPORT ? " (this kernel has no SocketCAN)" : "");
		return -e;
	}
	/* Receive nothing: without a filter every frame on the bus would queue up
	 * on a socket nobody reads. */
	if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, NULL, 0) < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot set the CAN filter: %s", strerror(e));
		close(fd);
		return -e;
	}
	struct ifreq ifr;
	memset(&ifr, 0, sizeof(ifr));
	snprintf(ifr.ifr_name, sizeof(ifr.ifr_name), "%s", iface);
	if (ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
		int e = errno;
		snprintf(err, errlen, "no CAN interface %s: %s", iface, strerror(e));
		close(fd);
		return -e;
	}
	int ifindex = ifr.ifr_ifindex;
	if (want_fd) {
		if (ioctl(fd, SIOCGIFMTU, &ifr) == 0 && ifr.ifr_mtu == (int)CANFD_MTU) {
			int on = 1;
			if (setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof(on)) == 0)
				s->fd_frames = true;
		}
		if (!s->fd_frames) {
			snprintf(err, errlen,
			         "%s does not do CAN FD (MTU is not %d): set can_fd = no "
			         "or configure the link with 'fd on'",
			         iface, (int)CANFD_MTU);
			close(fd);
			return -EOPNOTSUPP;
		}
	}
	struct sockaddr_can addr;
	memset(&addr, 0, sizeof(addr));
	addr.can_family = AF_CAN;
	addr.can_ifindex = ifindex;
	if (bind(fd, (struct sockaddr *)&addr, sizeof(addr)) < 0) {
		int e = errno;
		snprintf(err, errlen, "cannot bind to %s: %s", iface, strerror(e));
		close(fd);
		return -e;
	}
	s->fd = fd;
	out->ops = &sc_ops;
	out->ctx = s;
	out->stats = &s->stats;
	return 0;
}
