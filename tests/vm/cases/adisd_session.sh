# adisd, unmodified, against the emulated sensor behind real kernel
# interfaces: spidev ioctls on the CUSE /dev/spidev0.0, data-ready as gpio-sim
# edge events, the stream on vcan0, recorded by can-utils' candump -l.
#
# Environment (from run-vm.sh --env): SCENARIO (file under /test), SEED,
# DURATION (adisd --duration, seconds of samples), FAULT (none, drdy, can,
# spidev), FAULT_AT and FAULT_LEN (seconds after adisd starts), LIMIT (a
# wall-clock bound for adisd, seconds).
# A fault is bracketed by marker frames 7FF#01 (start) and 7FF#02 (end) sent
# with cansend, so the host-side check can count samples before, during and
# after it in the candump log.
# Everything is written to tmpfs while adisd streams and copied to the 9p
# share (/out) at the end: a 9p write makes the guest wait for the host, and
# under icount (see run-vm.sh) waiting advances the guest clock, which would
# show up as a data-ready hiccup that is the harness's, not adisd's.
. /test/lib.sh
: "${SEED:=1}" "${FAULT:=none}" "${FAULT_AT:=4}" "${FAULT_LEN:=2}" "${LIMIT:=120}"

check "vcan0 up" setup_vcan
check "gpio-sim chip live" setup_gpio_sim
check "cuse loaded" modprobe cuse

server=0
start_server() {
	# The server is the hardware: real-time priority, so no other guest
	# process (the monitor's top, candump's writes) delays a data-ready edge.
	spidev_cuse --rt-priority 50 --scenario "/test/$SCENARIO" --seed "$SEED" \
		--dio1 "$GPIO_SIM_DIR/sim_gpio0/pull" --dio2 "$GPIO_SIM_DIR/sim_gpio1/pull" \
		--stats "/tmp/spidev_cuse.$server.stats" --truth /tmp/truth.json \
		2>>/tmp/spidev_cuse.log &
	cuse_pid=$!
	server=$((server + 1))
	wait_for /dev/spidev0.0 50
}
check "/dev/spidev0.0 up" start_server

mkdir -p /tmp/candump
(cd /tmp/candump && exec candump -l -D vcan0) &
candump_pid=$!
sleep 0.3

t_start=$(cut -d' ' -f1 /proc/uptime)
adisd --config /test/adisd-vm.conf --sensor spidev:/dev/spidev0.0 \
	--drdy "$GPIO_CHIP:0" --can vcan0 --duration "$DURATION" --log /tmp/adisd.rec \
	>/tmp/adisd.stdout 2>/tmp/adisd.stderr &
adisd_pid=$!
# A watchdog instead of timeout(1): adisd exits 0 on SIGTERM, so the exit
# status alone cannot tell "finished its --duration" from "was stopped".
(sleep "$LIMIT" && kill -TERM "$adisd_pid" 2>/dev/null && touch /tmp/adisd.stopped) &
watchdog_pid=$!

# Every MONITOR guest seconds (default 5), name any process using more than
# half the CPU: a spinning process makes the icount guest's clock crawl, so a
# hang would otherwise end in qemu's timeout with nothing said. MONITOR=0 off.
if [ "${MONITOR:-5}" != 0 ]; then
	(while sleep "${MONITOR:-5}"; do
		top -b -n 1 | awk 'NR > 4 && $7 + 0 > 50 { print "monitor: busy: " $0 }'
	done) &
	monitor_pid=$!
fi

marker() { cansend vcan0 "7FF#0$1" || echo "marker $1 not sent"; }
case $FAULT in
none) ;;
drdy)
	sleep "$FAULT_AT"
	marker 1
	echo "fault: data-ready wire cut at $(cut -d' ' -f1 /proc/uptime) s"
	kill -USR1 "$cuse_pid"
	sleep "$FAULT_LEN"
	kill -USR2 "$cuse_pid"
	echo "fault: data-ready wire back at $(cut -d' ' -f1 /proc/uptime) s"
	marker 2
	;;
can)
	sleep "$FAULT_AT"
	marker 1
	echo "fault: vcan0 down at $(cut -d' ' -f1 /proc/uptime) s"
	ip link set vcan0 down
	sleep "$FAULT_LEN"
	ip link set vcan0 up
	echo "fault: vcan0 up at $(cut -d' ' -f1 /proc/uptime) s"
	marker 2
	;;
spidev)
	sleep "$FAULT_AT"
	marker 1
	echo "fault: spidev server stopped at $(cut -d' ' -f1 /proc/uptime) s"
	kill -TERM "$cuse_pid"
	wait "$cuse_pid"
	check "/dev/spidev0.0 gone" sh -c '! [ -e /dev/spidev0.0 ]'
	sleep "$FAULT_LEN"
	check "/dev/spidev0.0 back" start_server
	echo "fault: spidev server back at $(cut -d' ' -f1 /proc/uptime) s"
	marker 2
	;;
*) echo "unknown FAULT $FAULT" ;;
esac

wait "$adisd_pid"
rc=$?
kill "$watchdog_pid" 2>/dev/null
[ -n "${monitor_pid:-}" ] && kill "$monitor_pid" 2>/dev/null
t_end=$(cut -d' ' -f1 /proc/uptime)
echo "adisd ran from $t_start s to $t_end s of uptime, exit status $rc"
if [ -e /tmp/adisd.stopped ]; then outcome=stopped; else outcome=finished; fi
echo "$outcome" >/out/adisd.outcome
if [ "$FAULT" = spidev ]; then
	# Whether adisd gets back to streaming once the device returns is judged
	# on the host (vm_adisd_fault_spidev_recovery) from adisd.outcome and the
	# log; here: no crash, a clear error, retries with a growing backoff.
	check "adisd did not crash (exit $rc)" [ "$rc" -eq 0 ]
	check "adisd retried with a growing backoff" \
		sh -c "grep -q 'retrying in 0.100 s' /tmp/adisd.stderr && grep -q 'retrying in 0.200 s' /tmp/adisd.stderr"
else
	check "adisd finished its --duration $DURATION by itself (within $LIMIT s)" [ "$outcome" = finished ]
	check "adisd exits 0" [ "$rc" -eq 0 ]
fi
case $FAULT in
can)
	# Frames that could not be sent while vcan0 was down are counted
	# (ENOBUFS drops or send errors), not lost silently.
	check "adisd counted the frames it could not send while vcan0 was down" \
		grep -Eq 'CAN sink 0: sent [0-9]+, (dropped [1-9]|dropped [0-9]+, errors [1-9])' /tmp/adisd.stderr
	;;
spidev)
	check "adisd logged why the SPI transfers failed" \
		grep -Eiq 'SPI.*(not connected|no such device|cannot open)' /tmp/adisd.stderr
	;;
esac
sleep 0.2
kill -INT "$candump_pid"
wait "$candump_pid"
kill -TERM "$cuse_pid"
wait "$cuse_pid"
check "spidev server exits cleanly" [ $? -eq 0 ]
# It configured the part through spidev ioctls and paced on gpio-sim edges,
# never on its timer fallback, and its frames kept the datasheet's timing.
check "adisd configured the sensor (register writes seen by the emulator)" \
	grep -Eq 'emu_writes=[1-9]' /tmp/spidev_cuse.0.stats
check "adisd's SPI frames met the datasheet timing (no emulator violations)" \
	sh -c '! grep -Eq "emu_timing_violations=[1-9]" /tmp/spidev_cuse.*.stats'
check "adisd paced on data-ready edges, not its timer" \
	grep -Eq 'counters: edges [1-9][0-9]*, .*timer idle reads 0' /tmp/adisd.stderr
check "every data-ready edge reached the line (harness: edges_lost=0)" \
	sh -c '! grep -Eq "edges_lost=[1-9]" /tmp/spidev_cuse.*.stats'
cp /tmp/candump/candump-*.log /out/candump.log
cp /tmp/adisd.rec /tmp/adisd.stdout /tmp/adisd.stderr /tmp/spidev_cuse.* /tmp/truth.json /out/
check "candump log written" [ -s /out/candump.log ]
echo "candump log: $(wc -l </out/candump.log) lines"
cat /tmp/spidev_cuse.*.stats
echo "--- adisd stderr (last 40 lines)"
tail -n 40 /tmp/adisd.stderr
summary
