# The CUSE spidev server on its own: an ordinary spidev + libgpiod client
# (spicheck) configures the emulated ADIS16350 through real spidev ioctls and
# sees its data-ready pulses as gpio-sim edge events. No adisd involved.
. /test/lib.sh

check "vcan0 up" setup_vcan
check "gpio-sim chip live" setup_gpio_sim
check "cuse loaded" modprobe cuse
spidev_cuse --rt-priority 50 --scenario /test/static-short.scn --seed 7 \
	--dio1 "$GPIO_SIM_DIR/sim_gpio0/pull" --dio2 "$GPIO_SIM_DIR/sim_gpio1/pull" \
	--stats /out/spidev_cuse.stats 2>/tmp/cuse.log &
cuse_pid=$!
check "/dev/spidev0.0 appears" wait_for /dev/spidev0.0 50
check "spicheck against /dev/spidev0.0" spicheck /dev/spidev0.0 "$GPIO_CHIP" 0
kill -TERM $cuse_pid
wait $cuse_pid
check "spidev_cuse exits cleanly on SIGTERM" [ $? -eq 0 ]
check "/dev/spidev0.0 gone after the server stops" sh -c '! [ -e /dev/spidev0.0 ]'
cat /tmp/cuse.log
summary
