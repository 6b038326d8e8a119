#!/bin/sh
# The whole `mpcal fit` on the ten-minute text session (host/README.md, Performance,
# row B): RUNS interleaved runs of each mpcal given, medians of the wall time and of the
# CPU time (user + system, from getrusage of the children, so the threads' time counts),
# and with two binaries whether they print and write the same (the calibration file
# compared without its "created" time).
# usage: tests/bench/host/bench_fit_text.sh BUILD_DIR [RUNS] [OTHER_MPCAL] [WORK_DIR]
set -eu
build=${1:?usage: bench_fit_text.sh BUILD_DIR [RUNS] [OTHER_MPCAL] [WORK_DIR]}
runs=${2:-11}
other=${3:-}
work=${4:-/tmp/mpcal_bench_fit_text}
mkdir -p "$work"
[ -s "$work/s10.csv" ] ||
	"$build/tests/bench/host/mpcal_make_session" "$work/s10.csv" 10 --accel-only >/dev/null
python3 - "$work" "$runs" "$build/host/mpcal" $other <<'PY'
import os, resource, statistics, subprocess, sys, time
work, runs, bins = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
def args(b, i):
    return [b, "fit", os.path.join(work, "s10.csv"), "--columns", "t,ax,ay,az",
            "--accel-unit", "g", "--latitude", "39.36", "--height", "200", "-q",
            "-o", os.path.join(work, f"c{i}.json")]
def run(cmd):
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, check=True).stdout
    t1 = time.perf_counter()
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return (t1 - t0) * 1e3, cpu * 1e3, out
res = [[] for _ in bins]
outs = [None for _ in bins]
for _ in range(runs):
    for i, b in enumerate(bins):
        w, c, out = run(args(b, i))
        res[i].append((w, c))
        outs[i] = out.replace(f"c{i}.json".encode(), b"c.json")
def pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(q * len(xs)))]
for i, b in enumerate(bins):
    walls = [r[0] for r in res[i]]
    w = statistics.median(walls); c = statistics.median(r[1] for r in res[i])
    # the wall time of a two-thread run is bimodal on a machine whose CPUs are shared
    print(f"{b}: {runs} runs, median wall {w:.1f} ms (10th-90th percentile "
          f"{pct(walls, 0.1):.1f}-{pct(walls, 0.9):.1f}), median CPU (user + system) {c:.1f} ms")
print(f"load {os.getloadavg()[0]:.1f}")
if len(bins) == 2:
    def body(i):
        with open(os.path.join(work, f"c{i}.json")) as f:
            return [l for l in f if '"created"' not in l]
    same = outs[0] == outs[1] and body(0) == body(1)
    print("output and calibration file: " + ("the same" if same else "DIFFERENT"))
    sys.exit(0 if same else 1)
PY
