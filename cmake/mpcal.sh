#!/usr/bin/env bash
# One entry point for setting up and running mpcal on Debian 12.
#   cmake/mpcal.sh demo            install what is missing, build, run the demo on the emulated ADIS16350
#   cmake/mpcal.sh test            install what is missing, build, run every test (ctest)
#   cmake/mpcal.sh asan            the same tests in the AddressSanitizer/UBSan build
#   cmake/mpcal.sh cross ARCH      firmware cross build for aarch64|armhf, tests under qemu-user, .deb
# Run as root, or as a user who may use sudo: missing Debian packages are installed with apt-get.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$here"
jobs=$(nproc 2>/dev/null || echo 2)

log() { printf '\033[1m==> %s\033[0m\n' "$*" >&2; }
die() { printf 'mpcal.sh: %s\n' "$*" >&2; exit 1; }

as_root() {
	if [ "$(id -u)" -eq 0 ]; then "$@"
	elif command -v sudo >/dev/null 2>&1; then sudo "$@"
	else die "need root to run: $* (run as root or install sudo)"; fi
}

# Packages, by job. Everything comes from Debian 12's archive.
pkgs_build=(build-essential cmake ninja-build pkgconf git
	libeigen3-dev nlohmann-json3-dev libcli11-dev libinih-dev libgpiod-dev gpiod libgtest-dev
	can-utils dpkg-dev file)
pkgs_vm=(qemu-system-x86 busybox-static cpio xz-utils zstd kmod libfuse3-dev fuse3 bc flex bison libelf-dev libssl-dev)
pkgs_cross_common=(qemu-user)
pkgs_cross_aarch64=(gcc-aarch64-linux-gnu g++-aarch64-linux-gnu pkgconf:arm64
	libgpiod-dev:arm64 libinih-dev:arm64 libgtest-dev:arm64)
pkgs_cross_armhf=(gcc-arm-linux-gnueabihf g++-arm-linux-gnueabihf pkgconf:armhf
	libgpiod-dev:armhf libinih-dev:armhf libgtest-dev:armhf)

missing_packages() {
	local p
	for p in "$@"; do
		dpkg-query -W -f='${Status}\n' "$p" 2>/dev/null | grep -q '^install ok installed$' || echo "$p"
	done
}

ensure_packages() {
	local missing
	mapfile -t missing < <(missing_packages "$@")
	[ "${#missing[@]}" -eq 0 ] && return 0
	log "installing Debian packages: ${missing[*]}"
	local arch
	for arch in $(printf '%s\n' "${missing[@]}" | sed -n 's/.*:\(arm64\|armhf\)$/\1/p' | sort -u); do
		dpkg --print-foreign-architectures | grep -qx "$arch" || as_root dpkg --add-architecture "$arch"
	done
	as_root env DEBIAN_FRONTEND=noninteractive apt-get update -qq
	as_root env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

configure_build() { # preset
	cmake --preset "$1" >/dev/null
	cmake --build --preset "$1" -j "$jobs"
}

run_tests() { # preset [ctest args...]
	local preset=$1; shift
	ctest --preset "$preset" -j "$jobs" "$@"
}

cmd_test() {
	ensure_packages "${pkgs_build[@]}"
	# The VM integration tests need these; without them they report skipped.
	ensure_packages "${pkgs_vm[@]}" || log "VM test packages unavailable: those tests will be skipped"
	log "configuring and building (preset default)"
	configure_build default
	log "running every test"
	run_tests default "$@"
}

cmd_asan() {
	ensure_packages "${pkgs_build[@]}"
	log "configuring and building (preset asan: AddressSanitizer + UndefinedBehaviorSanitizer)"
	configure_build asan
	run_tests asan "$@"
}

cmd_cross() { # aarch64|armhf
	local arch=${1:-}
	case "$arch" in
	aarch64) ensure_packages "${pkgs_cross_common[@]}" "${pkgs_cross_aarch64[@]}" ;;
	armhf) ensure_packages "${pkgs_cross_common[@]}" "${pkgs_cross_armhf[@]}" ;;
	*) die "cross: say aarch64 or armhf" ;;
	esac
	shift
	log "cross build for $arch (firmware only), tests under qemu-user"
	configure_build "$arch"
	run_tests "$arch" "$@"
	log "packaging"
	(cd "build/$arch" && cpack -G DEB >/dev/null)
	ls build/"$arch"/packages/*.deb
}

cmd_demo() {
	ensure_packages "${pkgs_build[@]}"
	log "configuring and building (preset default)"
	configure_build default
	local bin=build/default out=out/demo scenario=common/scenarios/paper39.scn
	mkdir -p "$out"
	for tool in "$bin/firmware/adisd" "$bin/host/mpcal"; do
		[ -x "$tool" ] || die "$tool was not built"
	done
	log "1/4 adisd acquires the paper's 39-position session from the emulated ADIS16350"
	"$bin/firmware/adisd" --sensor "emu:$scenario" --seed 1 \
		--can-log "$out/session.candump" --log "$out/session.adisrec" \
		--emu-truth "$out/truth.json"
	log "2/4 mpcal finds the static poses"
	"$bin/host/mpcal" detect "$out/session.candump" | tail -n 15
	log "3/4 mpcal fits the multi-position model (eq. 10-11)"
	"$bin/host/mpcal" fit "$out/session.candump" --truth "$out/truth.json" -o "$out/calibration.json"
	log "4/4 adisd applies the calibration to a second session; mpcal checks the static norms"
	"$bin/firmware/adisd" --sensor "emu:$scenario" --seed 2 --calib "$out/calibration.json" \
		--can-log "$out/calibrated.candump"
	"$bin/host/mpcal" check "$out/calibrated.candump"
	log "outputs written to $here/$out:"
	ls -l "$out"
}

case "${1:-}" in
demo) shift; cmd_demo "$@" ;;
test) shift; cmd_test "$@" ;;
asan) shift; cmd_asan "$@" ;;
cross) shift; cmd_cross "$@" ;;
*) sed -n '2,8p' "$0" >&2; exit 64 ;;
esac
