#!/bin/busybox sh
# /init of the test VM (busybox only). Brings up what every test needs, runs
# /test/run.sh with its output on the second serial port, and hands the exit
# status to the host through the isa-debug-exit device: qemu then exits with
# (byte << 1) | 1, so run.sh's 0 (pass) becomes 1, 1 (fail) 3, 77 (skip) 5.
/bin/busybox --install -s /bin
export PATH=/test/bin:/bin
mount -t proc none /proc
mount -t sysfs none /sys
mount -t devtmpfs none /dev
mount -t tmpfs none /tmp
mount -t tmpfs none /run
exec </dev/null >/dev/ttyS1 2>&1

status=1
finish() {
	sync
	case $status in
	0) byte='\000' ;;
	77) byte='\002' ;;
	*) byte='\001' ;;
	esac
	printf "$byte" | dd of=/dev/port bs=1 seek=244 count=1 2>/dev/null
	# Only reached if the debug-exit device is missing.
	poweroff -f
}

# configfs is a module in Debian, and gpio-sim needs it mounted.
if ! modprobe configfs || ! mount -t configfs none /sys/kernel/config; then
	echo "init: cannot mount configfs"
	finish
fi
mount -t debugfs none /sys/kernel/debug 2>/dev/null
if modprobe virtio_pci && modprobe 9pnet_virtio && modprobe 9p &&
	mount -t 9p -o trans=virtio,version=9p2000.L,msize=262144 out /out; then
	:
else
	echo "init: cannot mount the 9p result share on /out"
	finish
fi
ip link set lo up
echo "init: kernel $(uname -r), up $(cut -d' ' -f1 /proc/uptime) s"
. /test/env
sh /test/run.sh
status=$?
echo "init: run.sh exited $status after $(cut -d' ' -f1 /proc/uptime) s of uptime"
finish
