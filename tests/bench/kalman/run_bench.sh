#!/bin/sh
# Instructions per filter update: the difference of runs with N and 2N updates
# (start-up and input generation cancel), divided by N.
#   run_bench.sh native BENCH_DIR          callgrind on x86-64 (valgrind)
#   run_bench.sh qemu BENCH_DIR PLUGIN.so  a cross build under qemu-user with
#                                          the instruction-counting plugin
# BENCH_DIR holds the programs: BUILD/tests/bench/kalman.
set -eu
mode=$1
dir=$2
N=${N:-10000}
if [ "$mode" = qemu ]; then
	plugin=$3
	QEMU_ARCH=${QEMU_ARCH:-aarch64}
	QEMU_TRIPLET=${QEMU_TRIPLET:-aarch64-linux-gnu}
fi
count() {
	if [ "$mode" = native ]; then
		valgrind --tool=callgrind --callgrind-out-file=/dev/null "$@" 2>&1 >/dev/null |
		    sed -n 's/.*Collected : \([0-9]*\).*/\1/p'
	else
		qemu-"$QEMU_ARCH" -L "/usr/$QEMU_TRIPLET" -plugin "$plugin" -d plugin "$@" 2>&1 |
		    sed -n 's/^insns \([0-9]*\)$/\1/p'
	fi
}
per_update() { # name prog [extra arg]
	name=$1
	shift
	prog=$1
	shift
	[ -x "$prog" ] || { echo "$name: $prog not built, skipped"; return 0; }
	a=$(count "$prog" "$N" "$@")
	b=$(count "$prog" $((2 * N)) "$@")
	echo "$name: $(( (b - a) / N )) instructions per update ($a for N=$N, $b for 2N)"
}
per_update "fixed point (3 axes + covariance)" "$dir/bench_kf_fixed"
per_update "float32 twin" "$dir/bench_kf_float"
per_update "double reference, 9-state Eigen" "$dir/bench_kf_reference"
per_update "double reference, 3x3 block form" "$dir/bench_kf_reference" block
