#!/bin/busybox sh
# /init of the hardware-in-the-loop guest (busybox sh, PID 1). Built into the initramfs by
# tests/hil/run-vm.sh. It loads the CAN and gpio-sim modules, brings up vcan0 and a gpio-sim chip,
# runs every stage whose binaries are present, and writes one line per stage to the result port:
#
#   HIL-STAGE <name> PASS|FAIL|SKIP <detail>
#   HIL-ARTIFACT-BEGIN <name> ... base64 ... HIL-ARTIFACT-END <name>
#   HIL-VERDICT PASS|FAIL
#
# The kernel command line gives hil_result=<device of the result port> and hil_arch=<arch>
# (unknown key=value words arrive here as environment variables).

/bin/busybox --install -s /bin
export PATH=/hil/bin:/usr/bin:/bin:/sbin
export HOME=/root

mount -t proc proc /proc
mount -t sysfs sysfs /sys
mount -t devtmpfs devtmpfs /dev
mkdir -p /tmp /dev/pts /root
mount -t tmpfs tmpfs /tmp

log() { echo "[hil-guest] $*"; }

# Modules first (the virtio console carries the result port on arm64).
while read -r mod; do
  [ -n "$mod" ] || continue
  insmod "/lib/modules/hil/$mod" || log "insmod $mod failed"
done < /lib/modules/hil/load-order

RESULT=${hil_result:-/dev/ttyS1}
n=0
while [ ! -c "$RESULT" ] && [ $n -lt 50 ]; do sleep 0.1; n=$((n + 1)); done
if [ ! -c "$RESULT" ]; then
  log "result port $RESULT missing: verdict goes to the console"
  RESULT=/dev/console
fi

say() { echo "$*" > "$RESULT"; echo "[hil-guest] $*"; }
FAILED=0

# stage NAME FUNCTION: runs FUNCTION, which returns 0 (pass), 77 (skip) or other (fail) and may
# set DETAIL.
stage() {
  name=$1
  shift
  DETAIL=
  log "=== stage $name"
  "$@"
  rc=$?
  if [ $rc -eq 0 ]; then
    say "HIL-STAGE $name PASS ${DETAIL:-ok}"
  elif [ $rc -eq 77 ]; then
    say "HIL-STAGE $name SKIP ${DETAIL:-skipped}"
  else
    FAILED=1
    say "HIL-STAGE $name FAIL ${DETAIL:-exit $rc}"
  fi
}

artifact() {
  [ -f "$2" ] || return 0
  echo "HIL-ARTIFACT-BEGIN $1" > "$RESULT"
  base64 "$2" > "$RESULT"
  echo "HIL-ARTIFACT-END $1" > "$RESULT"
}

# Waits for PID at most SECONDS; kills it on timeout. Returns its exit code (124 on timeout).
wait_for() {
  pid=$1
  limit=$2
  t=0
  while kill -0 "$pid" 2>/dev/null; do
    if [ $t -ge $((limit * 10)) ]; then
      kill "$pid" 2>/dev/null
      wait "$pid" 2>/dev/null
      return 124
    fi
    sleep 0.1
    t=$((t + 1))
  done
  wait "$pid"
}

# ---------------------------------------------------------------------------------------------
# Rig: vcan0 and the gpio-sim chip.

setup_vcan() {
  ip link add dev vcan0 type vcan || { DETAIL="ip link add vcan0 failed"; return 1; }
  ip link set dev vcan0 mtu 72 || { DETAIL="vcan0 mtu 72 (CAN FD) refused"; return 1; }
  ip link set dev vcan0 up || { DETAIL="vcan0 up failed"; return 1; }
  mtu=$(cat /sys/class/net/vcan0/mtu)
  [ "$mtu" = 72 ] || { DETAIL="vcan0 mtu is $mtu"; return 1; }
  DETAIL="vcan0 up, mtu 72 (CAN FD)"
}

GPIO_LABEL=levelscan-sim
TRIGGER_LINE=scan-trigger
STATUS_LINE=scan-status
READY_LINE=scan-ready
TRIGGER_OFFSET=0
STATUS_OFFSET=1
READY_OFFSET=2

setup_gpio_sim() {
  mkdir -p /sys/kernel/config
  mount -t configfs configfs /sys/kernel/config 2>/dev/null
  cfg=/sys/kernel/config/gpio-sim
  [ -d "$cfg" ] || { DETAIL="no $cfg (gpio-sim not loaded)"; return 1; }
  dev=$cfg/levelscan
  mkdir "$dev" "$dev/bank0" || { DETAIL="mkdir in configfs failed"; return 1; }
  echo 4 > "$dev/bank0/num_lines"
  echo "$GPIO_LABEL" > "$dev/bank0/label"
  for spec in "$TRIGGER_OFFSET:$TRIGGER_LINE" "$STATUS_OFFSET:$STATUS_LINE" \
              "$READY_OFFSET:$READY_LINE" "3:spare"; do
    mkdir "$dev/bank0/line${spec%%:*}"
    echo "${spec#*:}" > "$dev/bank0/line${spec%%:*}/name"
  done
  echo 1 > "$dev/live" || { DETAIL="gpio-sim live=1 failed"; return 1; }
  GPIO_DEV=$(cat "$dev/dev_name")
  GPIO_CHIP=$(cat "$dev/bank0/chip_name")
  GPIO_SYSFS=/sys/devices/platform/$GPIO_DEV/$GPIO_CHIP
  [ -e "$GPIO_SYSFS/sim_gpio$TRIGGER_OFFSET/pull" ] || { DETAIL="no $GPIO_SYSFS"; return 1; }
  [ -c "/dev/$GPIO_CHIP" ] || { DETAIL="no /dev/$GPIO_CHIP"; return 1; }
  DETAIL="$GPIO_LABEL is /dev/$GPIO_CHIP, sysfs $GPIO_SYSFS"
}

pull() { echo "pull-$2" > "$GPIO_SYSFS/sim_gpio$1/pull"; }
sim_value() { cat "$GPIO_SYSFS/sim_gpio$1/value"; }

# ---------------------------------------------------------------------------------------------
# Rig proofs with can-utils and libgpiod's tools.

FD64=000102030405060708090a0b0c0d0e0f101112131415161718191a1b1c1d1e1f202122232425262728292a2b2c2d2e2f303132333435363738393a3b3c3d3e3f

rig_can() {
  command -v candump >/dev/null || { DETAIL="no can-utils in the image"; return 77; }
  candump -L -n 3 vcan0 > /tmp/rig-can.log 2>&1 &
  pid=$!
  sleep 0.3
  cansend vcan0 123#DEADBEEF || { DETAIL="cansend classic failed"; return 1; }
  cansend vcan0 1ABCDEF0#0102 || { DETAIL="cansend extended failed"; return 1; }
  cansend vcan0 456##1$FD64 || { DETAIL="cansend FD failed"; return 1; }
  wait_for $pid 5 || { DETAIL="candump did not get 3 frames"; cat /tmp/rig-can.log; return 1; }
  cat /tmp/rig-can.log
  grep -q " vcan0 123#DEADBEEF$" /tmp/rig-can.log || { DETAIL="classic frame lost"; return 1; }
  grep -q " vcan0 1ABCDEF0#0102$" /tmp/rig-can.log || { DETAIL="extended frame lost"; return 1; }
  grep -qi " vcan0 456##[0-9a-f]$FD64$" /tmp/rig-can.log || { DETAIL="64-byte FD frame lost"; return 1; }

  # A receive filter lets only 0x321 through.
  candump -L -n 1 vcan0,321:7FF > /tmp/rig-filter.log 2>&1 &
  pid=$!
  sleep 0.3
  cansend vcan0 320#01
  cansend vcan0 321#02
  wait_for $pid 5 || { DETAIL="filtered candump got nothing"; return 1; }
  grep -q " vcan0 321#02$" /tmp/rig-filter.log || { DETAIL="filter passed the wrong frame"; return 1; }

  # canplayer replays a candump log (recorded on can0) onto vcan0.
  i=0
  : > /tmp/rig-replay.log
  while [ $i -lt 50 ]; do
    printf '(%d.%06d) can0 %03X#%02X%02X\n' 1700000000 $((i * 1000)) $((0x200 + i)) $i $i \
      >> /tmp/rig-replay.log
    i=$((i + 1))
  done
  candump -L -n 50 vcan0 > /tmp/rig-replayed.log 2>&1 &
  pid=$!
  sleep 0.3
  canplayer -I /tmp/rig-replay.log vcan0=can0 || { DETAIL="canplayer failed"; return 1; }
  wait_for $pid 10 || { DETAIL="replay: candump got $(wc -l < /tmp/rig-replayed.log) of 50"; return 1; }
  cut -d' ' -f3 /tmp/rig-replay.log > /tmp/a
  cut -d' ' -f3 /tmp/rig-replayed.log > /tmp/b
  cmp -s /tmp/a /tmp/b || { DETAIL="replayed frames differ"; return 1; }
  DETAIL="classic, extended and 64-byte FD frames, a filter, a 50-frame canplayer replay"
}

rig_gpio() {
  command -v gpiodetect >/dev/null || { DETAIL="no libgpiod tools in the image"; return 77; }
  gpiodetect
  gpiodetect | grep -q "$GPIO_LABEL" || { DETAIL="gpiodetect does not list $GPIO_LABEL"; return 1; }
  found=$(gpiofind "$TRIGGER_LINE")
  [ "$found" = "$GPIO_CHIP $TRIGGER_OFFSET" ] || { DETAIL="gpiofind gave '$found'"; return 1; }

  # Input: the simulated pull is what a reader sees.
  pull $TRIGGER_OFFSET up
  v=$(gpioget "$GPIO_CHIP" $TRIGGER_OFFSET)
  [ "$v" = 1 ] || { DETAIL="pull-up read as $v"; return 1; }
  pull $TRIGGER_OFFSET down
  v=$(gpioget "$GPIO_CHIP" $TRIGGER_OFFSET)
  [ "$v" = 0 ] || { DETAIL="pull-down read as $v"; return 1; }

  # Edge events through the simulated interrupt (the patched irq_sim).
  gpiomon --num-events=2 "$GPIO_CHIP" $TRIGGER_OFFSET > /tmp/rig-mon.log 2>&1 &
  pid=$!
  sleep 0.5
  pull $TRIGGER_OFFSET up
  sleep 0.2
  pull $TRIGGER_OFFSET down
  wait_for $pid 5 || { DETAIL="gpiomon saw $(wc -l < /tmp/rig-mon.log) of 2 edges"; return 1; }
  cat /tmp/rig-mon.log
  grep -q RISING /tmp/rig-mon.log && grep -q FALLING /tmp/rig-mon.log ||
    { DETAIL="edges not reported as rising then falling"; return 1; }

  # Output: what a writer drives shows in sim_gpioN/value.
  for level in 1 0 1; do
    gpioset --mode=signal "$GPIO_CHIP" "$STATUS_OFFSET=$level" &
    pid=$!
    sleep 0.3
    v=$(sim_value $STATUS_OFFSET)
    kill $pid
    wait $pid 2>/dev/null
    [ "$v" = "$level" ] || { DETAIL="drove $level, sim value $v"; return 1; }
  done
  DETAIL="gpiodetect/gpiofind by label and name, pull-up/down read, rising+falling edges, output levels"
}

# ---------------------------------------------------------------------------------------------
# The project's binaries.

export LEVELSCAN_TEST_CAN_IFACE=vcan0
export LEVELSCAN_TEST_GPIO_CHIP_LABEL=$GPIO_LABEL
export LEVELSCAN_TEST_GPIO_TRIGGER_LINE=$TRIGGER_LINE
export LEVELSCAN_TEST_GPIO_STATUS_LINE=$STATUS_LINE
export LEVELSCAN_TEST_GPIO_READY_LINE=$READY_LINE
export LEVELSCAN_TEST_GPIO_TRIGGER_OFFSET=$TRIGGER_OFFSET
export LEVELSCAN_TEST_GPIO_STATUS_OFFSET=$STATUS_OFFSET
export LEVELSCAN_TEST_GPIO_READY_OFFSET=$READY_OFFSET

gtest_stage() {
  bin=/hil/bin/$1
  [ -x "$bin" ] || { DETAIL="$1 not in the image"; return 77; }
  # Each suite gets a fresh input level.
  pull $TRIGGER_OFFSET down
  export LEVELSCAN_TEST_GPIO_SYSFS=$GPIO_SYSFS
  timeout "${hil_test_timeout:-300}" "$bin" --gtest_color=no > "/tmp/$1.out" 2>&1
  rc=$?
  cat "/tmp/$1.out"
  summary=$(grep -E '^\[  (PASSED|FAILED)  \]' "/tmp/$1.out" | tr '\n' ' ')
  DETAIL="rc=$rc ${summary:-no gtest summary}"
  [ $rc -eq 0 ]
}

# The whole loop: a recorded scan replayed onto vcan0, the trigger toggled through gpio-sim,
# levelscan-fw answering on the bus, candump recording, the status line sampled over time.
# Written against the planned CLI (see tests/hil/README.md).
loop_stage() {
  fw=/hil/bin/levelscan-fw
  [ -x "$fw" ] || { DETAIL="levelscan-fw not in the image"; return 77; }
  scan=$(ls /hil/data/*.log 2>/dev/null | head -n 1)
  [ -n "$scan" ] || { DETAIL="no recorded scan log in /hil/data"; return 77; }
  src_if=$(sed -n '1s/^([^)]*) \([^ ]*\) .*/\1/p' "$scan")

  # Under TCG the firmware and candump read far slower than canplayer writes: socket buffers
  # big enough for the whole scan (about 1 KB per FD frame) keep the comparison about the code,
  # not about the emulator's speed. Only for this stage: the kernel tests ran with the defaults.
  rmem_default=$(cat /proc/sys/net/core/rmem_default)
  rmem_max=$(cat /proc/sys/net/core/rmem_max)
  echo 67108864 > /proc/sys/net/core/rmem_max
  echo 67108864 > /proc/sys/net/core/rmem_default

  pull $TRIGGER_OFFSET down
  candump -L vcan0 > /tmp/bus.log 2>/dev/null &
  dump=$!
  # Shell builtins only: TCG makes every fork expensive, and a short busy level must not slip
  # between two samples.
  st=$GPIO_SYSFS/sim_gpio$STATUS_OFFSET/value
  rd=$GPIO_SYSFS/sim_gpio$READY_OFFSET/value
  ( while :; do
      read -r up _ < /proc/uptime
      read -r vs < "$st"
      read -r vr < "$rd"
      echo "$up $vs $vr"
      usleep 5000
    done ) > /tmp/status.log &
  sampler=$!
  # The firmware is up when its first heartbeat (base 0x300 + 0x1F) is on the bus.
  candump -n 1 vcan0,31F:7FF > /dev/null 2>&1 &
  hb=$!
  # shellcheck disable=SC2086
  "$fw" --can vcan0 --fd --gpio-chip "$GPIO_LABEL" --trigger-line "$TRIGGER_LINE" \
    --status-line "$STATUS_LINE" --ready-line "$READY_LINE" --deterministic \
    --emit /tmp/fw.log ${hil_fw_args:-} > /tmp/fw.out 2>&1 &
  fwpid=$!
  wait_for $hb 60
  rc_hb=$?
  if ! kill -0 $fwpid 2>/dev/null || [ $rc_hb -ne 0 ]; then
    kill -TERM $fwpid 2>/dev/null
    wait $fwpid
    DETAIL="levelscan-fw not up (rc $?, heartbeat wait rc $rc_hb)"
    cat /tmp/fw.out
    kill $dump $sampler
    return 1
  fi

  pull $TRIGGER_OFFSET up
  canplayer -I "$scan" "vcan0=${src_if:-can0}"
  rc_play=$?
  # Results: the firmware raises the ready line once they are on the bus.
  t=0
  limit=$((${hil_loop_timeout:-300} * 5))
  while [ $t -lt $limit ] && [ "$(sim_value $READY_OFFSET)" != 1 ]; do
    sleep 0.2
    t=$((t + 1))
  done
  waited=$((t / 5))
  pull $TRIGGER_OFFSET down
  sleep 0.5
  # Stopped as a supervisor on the board would (SIGTERM; SIGINT of a background job of this
  # non-interactive shell may be ignored on entry, which a C program overrides but a test cannot
  # rely on).
  kill -TERM $fwpid
  wait_for $fwpid 10
  rc_fw=$?
  kill $dump $sampler 2>/dev/null
  wait $dump $sampler 2>/dev/null
  cat /tmp/fw.out
  echo "$rmem_max" > /proc/sys/net/core/rmem_max
  echo "$rmem_default" > /proc/sys/net/core/rmem_default

  sent=$(wc -l < /tmp/fw.log 2>/dev/null || echo 0)
  levels=$(cut -d' ' -f2,3 /tmp/status.log | uniq | tr ' \n' '/ ' | cut -c1-120)
  DETAIL="canplayer rc=$rc_play fw rc=$rc_fw, ready after ${waited}s, fw emitted $sent frames, status/ready levels $levels"
  [ $rc_play -eq 0 ] && [ $rc_fw -eq 0 ] && [ "$sent" -gt 0 ] || return 1
  # Every frame the firmware says it sent was seen on the bus.
  cut -d' ' -f3 /tmp/fw.log | sort > /tmp/a
  grep " vcan0 " /tmp/bus.log | cut -d' ' -f3 | sort > /tmp/b
  missing=$(grep -cvxFf /tmp/b /tmp/a)
  [ "$missing" -eq 0 ] || { DETAIL="$DETAIL; $missing emitted frames not on the bus"; return 1; }
  # Busy (status) went high for the scan, and later busy low with ready high: the results are out.
  awk '$2 == 1 { busy = NR } $2 == 0 && $3 == 1 && busy { ready = NR }
       END { exit !(busy && ready > busy) }' /tmp/status.log ||
    { DETAIL="$DETAIL; status never went busy then ready"; return 1; }
}

# ---------------------------------------------------------------------------------------------

log "kernel $(uname -r) on $(uname -m)"
stage vcan setup_vcan
stage gpio-sim setup_gpio_sim
stage rig-can rig_can
stage rig-gpio rig_gpio
stage can-kernel gtest_stage test_can_kernel
stage gpio-kernel gtest_stage test_gpio_kernel
stage loop loop_stage
artifact rig-can.log /tmp/rig-can.log
artifact fw.log /tmp/fw.log
artifact bus.log /tmp/bus.log
artifact status.log /tmp/status.log
artifact fw.out /tmp/fw.out

if [ $FAILED -eq 0 ]; then say "HIL-VERDICT PASS"; else say "HIL-VERDICT FAIL"; fi
sync
poweroff -f
