#!/bin/sh
# Regenerates the SPI traces in tests/data. They are EMULATOR RECORDINGS made
# by adisd (--record-spi) against the ADIS16350 emulator, not captures of a
# real sensor. Run from the repository root:
#   tests/data/regenerate.sh BUILD_DIR/firmware/adisd
set -eu
ADISD=${1:?usage: tests/data/regenerate.sh path/to/adisd}
D=tests/data
S=$D/scenarios
rec() { out=$1; shift; "$ADISD" "$@" --record-spi "$D/$out" 2>/dev/null; }
rec powerup.trace          --sensor emu:static9000 --rate native --duration 0.02
rec steady_200hz.trace     --sensor emu:static9000 --duration 0.5
rec ea_alarm.trace         --sensor emu:$S/ea_alarm.scn --rate native --duration 0.4
rec selftest_fail.trace    --sensor emu:$S/selftest_fail.scn --rate native --duration 0.1
rec disconnect_ones.trace  --sensor emu:$S/disconnect_ones.scn --rate native --duration 0.8
rec disconnect_zeros.trace --sensor emu:$S/disconnect_zeros.scn --rate native --duration 0.8
rec drdy_stop.trace        --sensor emu:$S/drdy_stop.scn --rate native --duration 0.8
rec timing_violation.trace --config $S/timing.conf --sensor emu:static9000 --rate native --duration 0.05
