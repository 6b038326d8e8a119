#!/bin/sh
# The gyro calibration from the motions between poses, against imu_tk's, on the same
# session: a ten-minute 200 Hz session after imu_tk's 50 s initial rest, in imu_tk's
# two-file layout (raw counts), made once in WORK_DIR by mpcal_imutk_session. RUNS
# whole-process runs of `mpcal fit --gyro --gyro-method poses` (and, when IMUTK_BIN is
# given, of imu_tk's test_imu_calib, accelerometer and gyro as its demo does),
# interleaved so that a busy machine slows both alike: medians of the wall time and of
# the CPU time (user + system), and the largest peak resident memory (the child's
# ru_maxrss from wait4, the figure `/usr/bin/time -f %M` prints). Then each result's
# errors against the session's truth.
# usage: tests/bench/host/bench_gyro_imutk.sh BUILD_DIR [RUNS] [IMUTK_BIN] [WORK_DIR]
# IMUTK_BIN: a test_imu_calib that takes the initial rest's sample count and the gyro's
# initial scale (rad/s per count) as its third and fourth arguments; '' to leave it out.
set -eu
build=${1:?usage: bench_gyro_imutk.sh BUILD_DIR [RUNS] [IMUTK_BIN] [WORK_DIR]}
runs=${2:-11}
imutk=${3:-}
work=${4:-/tmp/mpcal_bench_gyro_imutk}
mkdir -p "$work"
session=$build/tests/bench/host/mpcal_imutk_session
[ -s "$work/gyr.txt" ] || "$session" write "$work/acc.txt" "$work/gyr.txt" 10 50
python3 - "$build/host/mpcal" "$work" "$runs" "$imutk" <<'PY'
import math, os, statistics, subprocess, sys, time
mpcal, work, runs = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2]), int(sys.argv[3])
imutk = os.path.abspath(sys.argv[4]) if sys.argv[4] else ""
acc, gyr = os.path.join(work, "acc.txt"), os.path.join(work, "gyr.txt")
# the ADIS16350's nominal LSBs (common/include/mpcal/adis16350_regs.h), offset binary
counts = ["--accel-unit", "counts", "--accel-offset", "32768", "--accel-lsb", "0.002522",
          "--gyro-unit", "counts", "--gyro-offset", "32768", "--gyro-lsb", "0.07326"]
# the synthetic session's specific force has a norm of exactly 1 g
fit = [mpcal, "fit", "--accel-file", acc, "--gyro-file", gyr] + counts + [
    "--gravity", "9.80665", "--gyro", "--gyro-method", "poses", "-q",
    "-o", os.path.join(work, "c.json")]
# imu_tk: the 50 s rest at 200 Hz, the gyro's LSB in rad/s as the initial scale
imu = [imutk, acc, gyr, "10000", repr(0.07326 * math.pi / 180)] if imutk else None
def run(cmd):
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, status, ru = os.wait4(p.pid, 0)
    t1 = time.perf_counter()
    if status != 0:
        sys.exit(f"{cmd[0]} failed (status {status})")
    return (t1 - t0) * 1e3, (ru.ru_utime + ru.ru_stime) * 1e3, ru.ru_maxrss / 1024.0
res = {"mpcal": [], "imu_tk": []}
for _ in range(runs):
    res["mpcal"].append(run(fit))
    if imu:
        res["imu_tk"].append(run(imu))
for name, r in res.items():
    if r:
        print(f"{name}, {runs} runs: wall {statistics.median(x[0] for x in r):.1f} ms, "
              f"CPU {statistics.median(x[1] for x in r):.1f} ms (medians), "
              f"peak RSS {max(x[2] for x in r):.1f} MiB")
if imu:
    m, i = res["mpcal"], res["imu_tk"]
    print(f"imu_tk / mpcal: wall {statistics.median(x[0] for x in i) / statistics.median(x[0] for x in m):.1f}x, "
          f"CPU {statistics.median(x[1] for x in i) / statistics.median(x[1] for x in m):.1f}x, "
          f"peak RSS {max(x[2] for x in i) / max(x[2] for x in m):.1f}x")
PY
echo "mpcal against the truth:"
"$session" mpcal "$work/c.json"
if [ -n "$imutk" ]; then
	echo "imu_tk against the truth:"
	"$session" imutk "$work/test_imu_acc.calib" "$work/test_imu_gyro.calib"
fi
