#!/bin/bash
# Prepares, once per build tree, what the VM tests boot: a stock Debian kernel
# (uncompressed ELF vmlinux, booted through its PVH entry because in-guest
# decompression costs ~3 s under TCG), the few modules the tests need, gpio-sim
# built out of tree (Debian does not ship it) and busybox, packed as the base
# initramfs. It holds nothing of this project (the /init, the test programs and
# scripts go into a per-run cpio appended by run-vm.sh), so it never goes stale. Nothing is installed on the host: packages are fetched with
# `apt-get download` and unpacked into the cache.
#
# usage: prepare.sh CACHE_DIR
# exit:  0 ready (or already ready), 77 cannot prepare for an environmental
#        reason (written to CACHE_DIR/skip-reason), 1 a real failure.
set -euo pipefail

cache=${1:?usage: prepare.sh CACHE_DIR}
mkdir -p "$cache"
cache=$(cd "$cache" && pwd)

# Modules the in-VM scripts load; --show-depends adds their dependencies.
modules=(vcan can-raw cuse configfs 9p 9pnet_virtio virtio_pci)

# The reason is kept across runs (skip-history), so a skip that a later run
# cannot reproduce can still be explained.
skip() {
	echo "vm-prepare: SKIPPED: $*" | tee "$cache/skip-reason" >&2
	printf '%s %s\n' "$(date -u +%FT%TZ)" "$*" >>"$cache/skip-history"
	exit 77
}
# Apt's lists are rewritten while another apt-get runs (update, install), and the
# archive can be slow: such a moment is waited out, not turned into a skip.
# retry DESCRIPTION COMMAND...: up to 8 attempts over about 4 minutes.
retry() {
	local what=$1 attempt
	shift
	for attempt in 1 2 3 4 5 6 7 8; do
		"$@" && return 0
		[ "$attempt" -lt 8 ] || break
		echo "vm-prepare: $what failed (attempt $attempt of 8; apt busy or the archive slow?), retrying in $((attempt * 5)) s" >&2
		sleep $((attempt * 5))
	done
	return 1
}
fail() {
	echo "vm-prepare: FAILED: $*" >&2
	rm -f "$cache/ready"
	exit 1
}
step_t0=0
step() {
	local now
	now=$(date +%s%N)
	if [ "$step_t0" != 0 ]; then
		echo "vm-prepare:   $(((now - step_t0) / 1000000)) ms"
	fi
	step_t0=$now
	echo "vm-prepare: $*"
}

# A user (or a CI job) that does not want the VM tests says so.
if [ -n "${MPCAL_VM_SKIP:-}" ]; then
	echo "vm-prepare: SKIPPED: MPCAL_VM_SKIP is set: $MPCAL_VM_SKIP"
	exit 77
fi
if [ -f "$cache/ready" ] && [ -f "$cache/vmlinux" ] && [ -f "$cache/base.cpio.gz" ]; then
	echo "vm-prepare: cached ($(cat "$cache/ready"))"
	exit 0
fi
rm -f "$cache/ready" "$cache/skip-reason"

# Host tools. These come from Debian packages the project's setup installs;
# without them the tests cannot run here, which is a skip, not a failure.
need() { # need TOOL PACKAGE
	command -v "$1" >/dev/null 2>&1 || missing+=("$2")
}
missing=()
need qemu-system-x86_64 qemu-system-x86
need busybox busybox-static
need cpio cpio
need depmod kmod
need modprobe kmod
need xz xz-utils
need apt-get apt
need dpkg-deb dpkg
need make make
need gcc-12 gcc-12
[ -x /bin/busybox ] && grep -q dynamic <<<"$(file -b /bin/busybox 2>/dev/null)" && missing+=(busybox-static)
if [ ${#missing[@]} -gt 0 ]; then
	skip "host packages missing: apt-get install --no-install-recommends $(printf '%s\n' "${missing[@]}" | sort -u | tr '\n' ' ')"
fi
busybox=$(command -v busybox)
# Not "busybox --list | grep -q": under pipefail, grep leaving at the first match
# kills busybox with SIGPIPE while it still writes the list, and the pipeline then
# fails now and then, depending on scheduling (a skip that a rerun cannot reproduce).
applets=$("$busybox" --list)
if ! grep -qx modprobe <<<"$applets"; then
	skip "$busybox has no modprobe applet (install busybox-static)"
fi

# The ABI that linux-image-amd64 points to now; it rolls forward with point
# and security releases, so it is never hard-coded.
step "resolving the kernel ABI"
kernel_abi() {
	abi=$(apt-cache depends linux-image-amd64 2>/dev/null | sed -n 's/^ *Depends: linux-image-\([0-9].*-amd64\)$/\1/p' | head -n1)
	[ -n "$abi" ]
}
kernel_version() {
	ver=$(apt-cache show "linux-image-$abi" 2>/dev/null | sed -n 's/^Version: //p' | head -n1)
	[ -n "$ver" ]
}
retry "apt-cache depends linux-image-amd64" kernel_abi ||
	skip "apt-cache does not know linux-image-amd64 (run apt-get update)"
retry "apt-cache show linux-image-$abi" kernel_version ||
	skip "no version of linux-image-$abi in the apt lists"
series=$(echo "$abi" | sed -n 's/^\([0-9]*\.[0-9]*\)\..*/\1/p')  # 6.1
common=${abi%-amd64}-common                                     # 6.1.0-58-common
echo "vm-prepare: kernel $abi version $ver (series $series)"

# Every package from the same source upload, so the out-of-tree module is
# built from the sources of exactly the kernel that loads it.
debs="$cache/debs"
mkdir -p "$debs"
want=("linux-image-$abi=$ver" "linux-headers-$abi=$ver" "linux-headers-$common=$ver"
      "linux-kbuild-$series=$ver" "linux-source-$series=$ver")
step "downloading ${want[*]}"
todo=()
for p in "${want[@]}"; do
	name=${p%%=*}
	ls "$debs/${name}_${ver}_"*.deb >/dev/null 2>&1 || todo+=("$p")
done
if [ ${#todo[@]} -gt 0 ]; then
	# apt's sandbox user cannot write into a root-owned build tree; the
	# warning about downloading unsandboxed is expected.
	download() { (cd "$debs" && apt-get download -q "${todo[@]}") >"$cache/download.log" 2>&1; }
	if ! retry "apt-get download" download; then
		cat "$cache/download.log" >&2
		skip "apt-get download ${todo[*]} failed (Debian archive unreachable, or apt lists stale: apt-get update), see $cache/download.log"
	fi
fi
deb() { ls "$debs/${1}_${ver}_"*.deb; }

work="$cache/work"
rm -rf "$work"
mkdir -p "$work"

step "unpacking the kernel and selecting modules"
dpkg-deb -x "$(deb "linux-image-$abi")" "$work/image"
depmod -b "$work/image" "$abi"
mods="$work/initrd/lib/modules/$abi"
mkdir -p "$mods"
for m in "${modules[@]}"; do
	modprobe -d "$work/image" -S "$abi" --show-depends "$m" >"$work/deps" ||
		fail "module $m not in linux-image-$abi"
	while read -r kind path _; do
		[ "$kind" = insmod ] || continue
		rel=${path#"$work/image/lib/modules/$abi/"}
		mkdir -p "$mods/$(dirname "$rel")"
		cp "$path" "$mods/$rel"
	done <"$work/deps"
done
cp "$work/image/lib/modules/$abi/modules.builtin" "$work/image/lib/modules/$abi/modules.order" \
	"$work/image/lib/modules/$abi/modules.builtin.modinfo" "$mods/"

step "extracting the ELF vmlinux from the bzImage"
bz="$work/image/boot/vmlinuz-$abi"
u8() { od -An -tu1 -j "$2" -N1 "$1" | tr -d ' '; }
u32() { od -An -tu4 -j "$2" -N4 "$1" | tr -d ' '; }
setup_sects=$(u8 "$bz" $((0x1f1)))
payload_off=$(u32 "$bz" $((0x248)))
payload_len=$(u32 "$bz" $((0x24c)))
start=$(((setup_sects + 1) * 512 + payload_off))
payload() { dd if="$bz" iflag=skip_bytes,count_bytes skip="$start" count="$1" bs=1M status=none; }
magic=$(od -An -tx1 -j "$start" -N6 "$bz" | tr -d ' ')
case $magic in
fd377a585a00) payload "$payload_len" | xz -dc --single-stream >"$work/vmlinux" ;;
28b52ffd*)
	command -v zstd >/dev/null || skip "kernel payload is zstd: apt-get install zstd"
	# The kernel appends its decompressed size (4 bytes) after the frame.
	payload $((payload_len - 4)) | zstd -dc --memory=2048MB >"$work/vmlinux" ;;
*) fail "unknown kernel payload compression (magic $magic)" ;;
esac
[ "$(od -An -tx1 -N4 "$work/vmlinux" | tr -d ' ')" = 7f454c46 ] || fail "extracted vmlinux is not ELF"
grep -q '^CONFIG_PVH=y' "$work/image/boot/config-$abi" || fail "kernel $abi lacks CONFIG_PVH (cannot boot vmlinux directly)"

step "building gpio-sim out of tree from linux-source-$series"
hdr="$work/headers"
for p in "linux-headers-$abi" "linux-headers-$common" "linux-kbuild-$series"; do
	dpkg-deb -x "$(deb "$p")" "$hdr"
done
kdir="$hdr/usr/src/linux-headers-$abi"
# The arch Makefile includes the common one by absolute path; point it into the cache.
sed -i "s|^include /usr/src/|include $hdr/usr/src/|" "$kdir/Makefile"
src="$work/gpio-sim"
mkdir -p "$src"
dpkg-deb --fsys-tarfile "$(deb "linux-source-$series")" |
	tar -xO "./usr/src/linux-source-$series.tar.xz" | xz -dc |
	tar -x -C "$src" --strip-components=1 \
		"linux-source-$series/drivers/gpio/gpio-sim.c" \
		"linux-source-$series/drivers/gpio/gpiolib.h" \
		"linux-source-$series/kernel/irq/irq_sim.c"
mv "$src/drivers/gpio/gpio-sim.c" "$src/gpio-sim-main.c"
mv "$src/drivers/gpio/gpiolib.h" "$src/kernel/irq/irq_sim.c" "$src/"
# Debian builds neither GPIO_SIM nor IRQ_SIM. Link a private irq_sim into the
# module: without its exports (nothing else may use them), and with
# generic_handle_irq because irq_to_desc is not exported to modules.
sed -i -e '/^EXPORT_SYMBOL/d' \
	-e 's/handle_simple_irq(irq_to_desc(irqnum));/generic_handle_irq(irqnum);/' "$src/irq_sim.c"
grep -q 'generic_handle_irq(irqnum);' "$src/irq_sim.c" || fail "irq_sim.c of $ver no longer matches the patch"
printf 'obj-m := gpio-sim.o\ngpio-sim-y := gpio-sim-main.o irq_sim.o\n' >"$src/Kbuild"
make -s -C "$kdir" M="$src" modules CONFIG_DEBUG_INFO_BTF_MODULES= >"$work/gpio-sim.log" 2>&1 ||
	{ cat "$work/gpio-sim.log" >&2; fail "gpio-sim build failed"; }
mkdir -p "$mods/extra"
strip --strip-debug -o "$mods/extra/gpio-sim.ko" "$src/gpio-sim.ko"
vermagic=$(modinfo -F vermagic "$mods/extra/gpio-sim.ko")
grep -q "^$abi " <<<"$vermagic" || fail "gpio-sim.ko vermagic does not match $abi"

step "building the base initramfs"
root="$work/initrd"
mkdir -p "$root"/{bin,dev,proc,sys,tmp,out,run,mnt}
cp "$busybox" "$root/bin/busybox"
echo "$abi" >"$root/kernel-abi"
depmod -b "$root" "$abi"
(cd "$root" && find . | LC_ALL=C sort | cpio -o -H newc --quiet -R 0:0) | gzip -6 >"$work/base.cpio.gz"

mv "$work/vmlinux" "$cache/vmlinux"
mv "$work/base.cpio.gz" "$cache/base.cpio.gz"
cp "$work/image/boot/config-$abi" "$cache/config"
# The unpacked image and headers are large and fully regenerable from debs/.
rm -rf "$work"
echo "linux-image-$abi $ver, gpio-sim built, $(date -u +%FT%TZ)" >"$cache/ready"
step "done: $(cat "$cache/ready")"
