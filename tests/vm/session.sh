#!/bin/bash
# Host side of one adisd VM session: boots the VM with adisd, the CUSE
# server and can-utils, then checks the candump log it brought back
# (fit-check.sh fits the 39-position session's log, as its own test).
#
# usage: session.sh --name NAME --cache DIR --out DIR --adisd PATH --cuse PATH
#          --check PATH --scenario FILE --duration S [--fault none|drdy|can|spidev]
#          [--timeout S] [-- CHECK_ARGS...]
# CHECK_ARGS go to candump_check (bounds on gaps, samples, segments, health).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
name= cache= out= adisd= cuse= check= scenario= duration= fault=none timeout=300
while [ $# -gt 0 ]; do
	case $1 in
	--name) name=$2; shift 2 ;;
	--cache) cache=$2; shift 2 ;;
	--out) out=$2; shift 2 ;;
	--adisd) adisd=$2; shift 2 ;;
	--cuse) cuse=$2; shift 2 ;;
	--check) check=$2; shift 2 ;;
	--scenario) scenario=$2; shift 2 ;;
	--duration) duration=$2; shift 2 ;;
	--fault) fault=$2; shift 2 ;;
	--timeout) timeout=$2; shift 2 ;;
	--) shift; break ;;
	*) echo "session: unknown argument $1" >&2; exit 1 ;;
	esac
done
check_args=("$@")
# Tests that judge this session afterwards (vm_adisd_fault_spidev_recovery) must
# never see an earlier run's results when this one is skipped.
rm -rf "$out"
# adisd's wall-clock bound inside the VM: its --duration plus start-up and a
# fault's recovery, well inside the VM's own timeout.
limit=$((duration + 25))
[ "$limit" -lt "$((timeout - 20))" ] || { echo "session: --timeout $timeout too short for --duration $duration" >&2; exit 1; }

set +e
"$here/run-vm.sh" --cache "$cache" --out "$out" --timeout "$timeout" \
	--script "$here/cases/adisd_session.sh" --file "$here/cases/lib.sh=lib.sh" \
	--file "$scenario=$(basename "$scenario")" --file "$here/adisd-vm.conf=adisd-vm.conf" \
	--bin "$adisd" --bin "$cuse" --bin "$(command -v candump)" --bin "$(command -v cansend)" \
	--env "SCENARIO=$(basename "$scenario")" --env "DURATION=$duration" --env "FAULT=$fault" \
	--env "LIMIT=$limit"
rc=$?
set -e
[ $rc -eq 0 ] || exit $rc

log="$out/share/candump.log"
echo "session $name: checking $log"
# under pipefail the pipeline fails with the check; tested here, not left to set -e,
# so that the failure says what failed
if ! "$check" "$log" "${check_args[@]}" | tee "$out/candump_check.txt"; then
	echo "session $name: FAILED: candump log check"
	exit 1
fi

echo "session $name: passed (VM $(cat "$out/boot-seconds") s)"
