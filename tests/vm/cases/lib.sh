# Shared helpers of the in-VM test scripts (busybox sh). Sourced by each case.
passed=0
failed=0
check() { # check NAME COMMAND...: one line per check, counted
	name=$1
	shift
	if "$@"; then
		echo "ok   $name"
		passed=$((passed + 1))
	else
		echo "FAIL $name"
		failed=$((failed + 1))
	fi
}
summary() {
	echo "$passed passed, $failed failed"
	[ "$failed" -eq 0 ]
}

# vcan0, up.
setup_vcan() {
	modprobe vcan && modprobe can-raw &&
		ip link add dev vcan0 type vcan && ip link set vcan0 up
}

# A gpio-sim chip with one bank of 4 lines. Sets GPIO_CHIP (gpiochipN) and
# GPIO_SIM_DIR (the sysfs dir whose sim_gpioL/pull drives line L).
setup_gpio_sim() {
	modprobe gpio-sim || return 1
	d=/sys/kernel/config/gpio-sim/vm
	mkdir "$d" "$d/bank0" && echo 4 >"$d/bank0/num_lines" && echo 1 >"$d/live" || return 1
	GPIO_CHIP=$(cat "$d/bank0/chip_name")
	GPIO_SIM_DIR=/sys/devices/platform/$(cat "$d/dev_name")/$GPIO_CHIP
	[ -e "/dev/$GPIO_CHIP" ] && [ -e "$GPIO_SIM_DIR/sim_gpio0/pull" ]
}

# Waits up to $2 tenths of a second for path $1 to exist.
wait_for() {
	n=0
	while [ ! -e "$1" ]; do
		n=$((n + 1))
		[ "$n" -gt "$2" ] && return 1
		sleep 0.1
	done
}
