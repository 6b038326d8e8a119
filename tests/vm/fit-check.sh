#!/bin/bash
# Fits the candump log of the VM's 39-position session with mpcal and checks
# the result against the emulator's ground truth (fit_compare).
#
# usage: fit-check.sh MPCAL FIT_COMPARE CANDUMP_CHECK LOG TRUTH OUTDIR
# The VM session's poses dwell 1.5 s (not the paper's minutes), so the
# detector's settings are scaled down with them; the site (latitude, height)
# is the one the scenario states, as a user would give it for their lab. The
# whole session lies in the unit's warm-up (its poses end before the temperature
# settles), so the warm-up's poses are kept, as the truth comparison expects.
set -euo pipefail
mpcal=$1 compare=$2 check=$3 log=$4 truth=$5 out=$6
for f in "$mpcal" "$compare" "$check"; do
	[ -x "$f" ] || { echo "fit-check: SKIPPED: $f is not built"; exit 77; }
done
for f in "$log" "$truth"; do
	# ctest runs this only after vm_adisd_stream passed or was skipped.
	[ -s "$f" ] || { echo "fit-check: SKIPPED: $f missing (vm_adisd_stream did not run)"; exit 77; }
done
rm -rf "$out"
mkdir -p "$out"
read -r lat height < <("$compare" --site "$truth")
detect=(--min-dwell 0.6 --edge 0.15 --window 0.4)
fit=(fit --latitude "$lat" --height "$height" "${detect[@]}" --keep-warming-poses -o "$out/calib.json")

input=$log
if ! "$mpcal" "${fit[@]}" --format candump "$log" >"$out/fit.txt" 2>&1; then
	if grep -q 'built without the formats library' "$out/fit.txt"; then
		# This mpcal cannot read candump logs yet: decode the same log with
		# the project's CAN decoder into a text session and fit that.
		echo "fit-check: mpcal reads no candump logs in this build; fitting the log decoded to text"
		input=$out/session.txt
		"$check" "$log" --text "$input" >/dev/null
		"$mpcal" "${fit[@]}" "$input" >"$out/fit.txt" 2>&1 || {
			cat "$out/fit.txt"
			echo "fit-check: FAILED: mpcal fit"
			exit 1
		}
	else
		cat "$out/fit.txt"
		echo "fit-check: FAILED: mpcal fit"
		exit 1
	fi
fi
echo "fit-check: mpcal fit $input"
cat "$out/fit.txt"
if ! "$compare" "$truth" "$out/calib.json" | tee "$out/fit_compare.txt"; then
	echo "fit-check: FAILED: the calibration against the emulator's truth"
	exit 1
fi
