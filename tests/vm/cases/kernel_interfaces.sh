# The harness itself: the kernel interfaces adisd needs exist and work with
# real clients: vcan with can-utils, gpio-sim edges with libgpiod's gpiomon,
# and the cuse module for the spidev server. Runs without any project program.
. /test/lib.sh

can_roundtrip() {
	candump -n 1 -T 5000 vcan0 >/tmp/candump.txt &
	p=$!
	sleep 0.3
	cansend vcan0 123#DEADBEEF && wait $p && grep -q '123   \[4\]  DE AD BE EF' /tmp/candump.txt
}
gpio_edges() {
	gpiomon -n 2 "$GPIO_CHIP" 0 >/tmp/gpiomon.txt &
	p=$!
	sleep 0.3
	echo pull-up >"$GPIO_SIM_DIR/sim_gpio0/pull"
	sleep 0.1
	echo pull-down >"$GPIO_SIM_DIR/sim_gpio0/pull"
	wait $p && grep -q RISING /tmp/gpiomon.txt && grep -q FALLING /tmp/gpiomon.txt
}

check "vcan0 up" setup_vcan
check "candump sees cansend on vcan0" can_roundtrip
check "gpio-sim chip live" setup_gpio_sim
check "gpiomon sees gpio-sim edges" gpio_edges
check "cuse loaded (/dev/cuse)" sh -c 'modprobe cuse && [ -c /dev/cuse ]'
cat /tmp/candump.txt /tmp/gpiomon.txt
summary
