#!/bin/sh
# Runs a command (adisd) on a small tmpfs of its own, in a private mount
# namespace (unshare -rm: as root, and unprivileged where user namespaces are
# allowed), with a filler file leaving FREE_KIB of it free. With RELEASE=1 the
# filler is removed as soon as the command's stderr reports the disk full, so
# that writing can resume. The files it wrote and its stderr (stderr.txt) are
# copied to OUT (the tmpfs goes with the namespace). Exits with the command's
# status, or 77 with the reason when the namespace or the mount cannot be made.
# usage: disk_full.sh MNT OUT SIZE_KIB FREE_KIB RELEASE COMMAND ARGS...
set -u
if [ "${MPCAL_DISK_FULL_NS:-}" != 1 ]; then
	if ! command -v unshare >/dev/null 2>&1; then
		echo "skipped: unshare(1) is not installed" >&2
		exit 77
	fi
	if ! why=$(unshare -rm true 2>&1); then
		echo "skipped: unshare -rm is not permitted here: $why" >&2
		exit 77
	fi
	MPCAL_DISK_FULL_NS=1 exec unshare -rm sh "$0" "$@"
fi
mnt=$1 out=$2 size=$3 free=$4 release=$5
shift 5
if ! why=$(mount -t tmpfs -o "size=${size}k" tmpfs "$mnt" 2>&1); then
	echo "skipped: cannot mount a tmpfs in the namespace: $why" >&2
	exit 77
fi
avail=$(df -k "$mnt" | awk 'NR == 2 { print $4 }')
if [ "$avail" -gt "$free" ]; then
	dd if=/dev/zero of="$mnt/filler" bs=1k count=$((avail - free)) 2>/dev/null
fi
"$@" 2>"$out/stderr.txt" &
pid=$!
if [ "$release" = 1 ]; then
	while kill -0 "$pid" 2>/dev/null && ! grep -q 'No space left on device' "$out/stderr.txt" 2>/dev/null; do
		:
	done
	rm -f "$mnt/filler"
fi
wait "$pid"
rc=$?
for f in "$mnt"/*; do
	[ "$f" = "$mnt/filler" ] || cp "$f" "$out/"
done
exit "$rc"
