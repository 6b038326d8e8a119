#!/bin/bash
# Boots the prepared kernel with a per-run cpio (the /init, the test script,
# the test programs and their shared libraries) appended to the cached base
# initramfs, under qemu-system-x86_64 TCG with a timeout, and maps the result.
#
# usage: run-vm.sh --cache DIR --out DIR --script FILE [--bin PATH]...
#                  [--file SRC=DEST]... [--timeout S] [--mem MB]
#   --bin PATH     executable copied to /test/bin/, with its shared libraries
#   --file S=D     file copied to /test/D
#   --env K=V      exported to the test script (as /test/env)
#   --icount N     guest clock from the instruction count, 2^N ns per guest
#                  instruction, idle time skipped (qemu -icount shift=N,sleep=off);
#                  "off" for a real-time guest clock. Default: $MPCAL_VM_ICOUNT or 1.
# Why icount: under TCG a real-time guest clock jumps whenever the host
# deschedules the vCPU (the CI machine runs other tests beside the VM), and a
# 200 Hz data-ready stream then loses edges to the harness, not to adisd. With
# icount the guest is a steady ~500 MIPS machine whose time does not depend on
# the host's load; waiting costs no wall time.
# The VM sees DIR/share (--out) as /out (9p). The host keeps
# OUT/console.log (kernel console) and OUT/tests.log (the script's output).
# exit: 0 pass, 1 fail (or hang), 77 skipped (reason printed).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
cache= out= script= timeout=120 mem=512 icount=${MPCAL_VM_ICOUNT:-1}
bins=() files=() envs=()
while [ $# -gt 0 ]; do
	case $1 in
	--cache) cache=$2; shift 2 ;;
	--out) out=$2; shift 2 ;;
	--script) script=$2; shift 2 ;;
	--bin) bins+=("$2"); shift 2 ;;
	--file) files+=("$2"); shift 2 ;;
	--env) envs+=("$2"); shift 2 ;;
	--timeout) timeout=$2; shift 2 ;;
	--mem) mem=$2; shift 2 ;;
	--icount) icount=$2; shift 2 ;;
	*) echo "run-vm: unknown argument $1" >&2; exit 1 ;;
	esac
done
[ -n "$cache" ] && [ -n "$out" ] && [ -n "$script" ] || { echo "run-vm: --cache, --out and --script are required" >&2; exit 1; }

if [ -n "${MPCAL_VM_SKIP:-}" ]; then
	echo "run-vm: SKIPPED: MPCAL_VM_SKIP is set: $MPCAL_VM_SKIP"
	exit 77
fi
if [ ! -f "$cache/ready" ]; then
	if [ -f "$cache/skip-reason" ]; then
		echo "run-vm: SKIPPED: VM preparation was skipped: $(cat "$cache/skip-reason")"
	else
		echo "run-vm: SKIPPED: the VM cache $cache is not prepared (the vm_prepare test did not succeed)"
	fi
	exit 77
fi
command -v qemu-system-x86_64 >/dev/null || { echo "run-vm: SKIPPED: qemu-system-x86_64 missing (apt-get install qemu-system-x86)"; exit 77; }

rm -rf "$out"
mkdir -p "$out/share" "$out/root/test/bin"
root="$out/root"
cp "$here/init.sh" "$root/init"
cp "$script" "$root/test/run.sh"
chmod 755 "$root/init"
for kv in "${envs[@]}"; do
	printf 'export %s\n' "$(printf '%q' "$kv")" >>"$root/test/env"
done
touch "$root/test/env"
for f in "${files[@]}"; do
	src=${f%%=*}
	dst=$root/test/${f#*=}
	[ -f "$src" ] || { echo "run-vm: missing file $src" >&2; exit 1; }
	mkdir -p "$(dirname "$dst")"
	cp "$src" "$dst"
done
for b in "${bins[@]}"; do
	[ -x "$b" ] || { echo "run-vm: missing program $b" >&2; exit 1; }
	cp -L "$b" "$root/test/bin/"
	# Dynamic programs (Debian's candump, adisd as the firmware build links it)
	# take their libraries along at the same paths; static ones need none.
	for lib in $(ldd "$b" 2>/dev/null | grep -o '/[^ ]*' || true); do
		mkdir -p "$root$(dirname "$lib")"
		[ -e "$root$lib" ] || cp -L "$lib" "$root$lib"
	done
done
(cd "$root" && find . | LC_ALL=C sort | cpio -o -H newc --quiet -R 0:0) | gzip -1 >"$out/run.cpio.gz"
cat "$cache/base.cpio.gz" "$out/run.cpio.gz" >"$out/initrd.img"

accel=(-accel tcg)
[ "$icount" = off ] || accel+=(-icount "shift=$icount,sleep=off")

t0=$(date +%s%N)
set +e
timeout --kill-after=5 "$timeout" qemu-system-x86_64 "${accel[@]}" -m "$mem" -smp 1 \
	-nodefaults -no-user-config -display none -no-reboot \
	-serial "file:$out/console.log" -serial "file:$out/tests.log" \
	-device isa-debug-exit,iobase=0xf4,iosize=0x04 \
	-virtfs "local,path=$out/share,mount_tag=out,security_model=none" \
	-kernel "$cache/vmlinux" -initrd "$out/initrd.img" \
	-append "console=ttyS0 quiet panic=-1 rdinit=/init" </dev/null >"$out/qemu.log" 2>&1
rc=$?
set -e
t1=$(date +%s%N)
secs=$(awk -v n=$((t1 - t0)) 'BEGIN { printf "%.1f", n / 1e9 }')
echo "$secs" >"$out/boot-seconds"

cat "$out/tests.log"
case $rc in
1) echo "run-vm: VM passed in $secs s"; exit 0 ;;
5) echo "run-vm: SKIPPED inside the VM ($secs s)"; exit 77 ;;
3) verdict="the VM test failed" ;;
124 | 137) verdict="the VM hung (killed after ${timeout} s)" ;;
0) verdict="the VM powered off without a status (debug-exit not reached)" ;;
*) verdict="qemu exited with status $rc" ;;
esac
echo "run-vm: FAILED: $verdict after $secs s; qemu said:"
cat "$out/qemu.log"
echo "run-vm: kernel console (last 60 lines):"
tail -n 60 "$out/console.log"
exit 1
