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
	can-utils python3-can clang-format dpkg-dev file)
pkgs_vm=(qemu-system-x86 busybox-static cpio kmod xz-utils zstd libfuse3-dev)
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
	mkdir -p "build/$1"
	if ! cmake --build --preset "$1" -j "$jobs" >"build/$1/build.log" 2>&1; then
		tail -n 40 "build/$1/build.log" >&2
		die "build failed (preset $1); the whole log is build/$1/build.log"
	fi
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
	log "configuring and building (preset default; compiler output in build/default/build.log)"
	configure_build default
	local bin=build/default out=out/demo scenario=common/scenarios/paper39.scn
	# The scenarios' site: Rende (39.36 N, 200 m), the paper's university.
	local site=(--latitude 39.36 --height 200)
	rm -rf "$out"
	mkdir -p "$out"
	log "1/5 adisd acquires the paper's 39-position session from the emulated ADIS16350"
	"$bin/firmware/adisd" --sensor "emu:$scenario" --seed 1 \
		--can-log "$out/session.candump" --log "$out/session.adisrec" 2>"$out/adisd-session.log"
	grep -E 'sensor up|counters:|SPI bus time|recording:' "$out/adisd-session.log" | sed 's/^<[0-9]>/   /'
	"$bin/common/emulator/adis-emu" "$scenario" --seed 1 --truth "$out/truth.json" >/dev/null
	log "2/5 mpcal finds the static poses"
	"$bin/host/mpcal" detect "$out/session.candump" "${site[@]}" >"$out/detect.txt"
	tail -n 4 "$out/detect.txt"
	log "3/5 mpcal fits the multi-position model (eq. 10-11) to the CAN log"
	"$bin/host/mpcal" fit "$out/session.candump" "${site[@]}" --compare \
		--history "$out/fit-history.csv" -o "$out/calibration.json" >"$out/fit.txt"
	grep -E '^  fit:|^wrote' "$out/fit.txt"
	log "4/5 adisd applies the calibration to a second session; mpcal checks its static norms"
	"$bin/firmware/adisd" --sensor "emu:$scenario" --seed 2 --calib "$out/calibration.json" \
		--can-log "$out/calibrated.candump" 2>"$out/adisd-calibrated.log"
	grep -E '<6>adisd: calibration' "$out/adisd-calibrated.log" | sed 's/^<[0-9]>/   /'
	"$bin/host/mpcal" check "$out/calibration.json" "$out/calibrated.candump" "${site[@]}" >"$out/check.txt"
	tail -n 1 "$out/check.txt"
	log "5/5 the calibration (full report in $out/fit.txt), and the emulated unit's true values"
	sed -n '/^Accelerometer calibration/,/next orientation/p' "$out/fit.txt"
	echo "  true values of the emulated unit (the paper's Table 1), from $out/truth.json:"
	sed -n '/"accelerometer"/,/"misalignment"/p' "$out/truth.json" |
		grep -E '"(bias|scale|misalignment)"' | sed 's/^ */    /'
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
