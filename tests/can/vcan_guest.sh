#!/bin/sh
# Runs inside the test VM (scripts/vm/vm.sh run), cwd /share, vcan0 up.
# Inputs in /share: env.sh (paths, controller keys, durations), inject.sh (cansend lines).
# Every step leaves its files in /share and a line "<step> <exit status>" in steps.txt.
. /share/env.sh
: > /share/steps.txt
# candump records beside two busy processes on one TCG vCPU: give its socket room for
# the bursts it cannot drain while descheduled (SO_RCVBUFFORCE as root, capped by rmem_max)
echo 16777216 > /proc/sys/net/core/rmem_max 2>/dev/null
step() { echo "$1 $2" >> /share/steps.txt; echo "vcan_guest: $1 exit $2 (uptime $(cut -d' ' -f1 /proc/uptime) s)"; }
cut -d' ' -f1 /proc/uptime > /share/boot_s.txt
# the guest's CPU features (qemu's default model has no AVX: the baseline code paths run)
grep -m1 '^flags' /proc/cpuinfo > /share/cpu_flags.txt

# A step's children must not outlive it: reap [-g] PID RC [GRACE_S] waits for PID (a
# controller with --exit-on-last, ...) after the process it depends on (the rig) ended with
# RC. RC != 0 (the rig failed or lost the controller, so its last frame never came): PID is
# sent SIGTERM at once; RC 0: it has GRACE_S (default 20) to end by itself first. Either way
# SIGKILL 3 s after the SIGTERM; -g: to PID's process group (started with setsid: a python
# step and the satmd-ctrl it runs). Returns PID's exit status: one lost step fails its own
# test and the VM goes on to the next. On the passing path `wait` returns as PID exits.
reap() {
  _t=; [ "$1" = -g ] && { _t=-; shift; }
  _pid=$1; _grace=${3:-20}
  if [ "$2" != 0 ]; then kill -TERM "$_t$_pid" 2>/dev/null; _grace=0; fi
  ( sleep "$_grace"; kill -TERM "$_t$_pid" 2>/dev/null; sleep 3; kill -KILL "$_t$_pid" 2>/dev/null ) &
  _wd=$!
  wait "$_pid"; _rc=$?
  kill "$_wd" 2>/dev/null
  return $_rc
}

# 0. python3 and the tools in the guest: a raw CAN socket bound to vcan0 from the stdlib,
#    the DBC through cantools (one interpreter for both: each start costs the emulated CPU
#    2-4 s; the socket's step passed if its line was printed, the cantools one if all ran),
#    ./satmd's parser (imports numpy)
python3 -c "
import socket
s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW); s.bind(('vcan0',))
print('bound', s.getsockname()[0], flush=True)
import cantools
print(len(cantools.database.load_file('$DBC').messages), 'messages')
" > /share/python_smoke.out 2>&1
rc=$?
grep -q '^bound vcan0$' /share/python_smoke.out; step python_can_socket $?
step python_cantools $rc
(cd "$ROOT" && ./satmd --help) > /share/satmd_help.out 2>&1
step satmd_cli $?

# in-process reference and lockstep run of one model: PREFIX MODEL CONTROLLER-SETS
# (files /share/PREFIXinproc.*, /share/PREFIXlockstep.*, steps PREFIXinproc, PREFIXlockstep_emu/_ctrl),
# on the pairs' sweep (PAIR_SETS: the same 11 -> 35 Hz in 8 s; the equality is per sample)
pair() {
  $EMU run --model "$2" $PAIR_SETS --transport can-inproc --can-log /share/$1inproc.csv \
      --out /share/$1inproc --quiet > /share/$1inproc.out 2> /share/$1inproc.err
  step $1inproc $?
  $CTRL --can vcan0 --mode lockstep --exit-on-last $3 > /share/$1lockstep_ctrl.json 2> /share/$1lockstep_ctrl.err &
  ctrl=$!
  # $4: error frame class sent from a raw socket a few seconds into the run (both ends count it):
  #     cansend of an identifier with CAN_ERR_FLAG (0x20000000, linux/can/error.h) and 8 zero bytes
  if [ -n "${4:-}" ]; then
    (sleep 3; cansend vcan0 "$(printf '%08X' $((0x20000000 | $4)))#0000000000000000" \
       && echo "errframe: sent class $4") > /share/$1errframe.out 2>&1 &
  fi
  $EMU run --model "$2" $PAIR_SETS --can vcan0 --can-log /share/$1lockstep.csv \
      --out /share/$1lockstep --quiet > /share/$1lockstep.out 2> /share/$1lockstep.err
  rc=$?; step $1lockstep_emu $rc
  reap $ctrl $rc
  step $1lockstep_ctrl $?
}

# 1.-2. the model in process through the codec (same CPU as below), then in lockstep over
#    vcan0, recorded with candump -L (into tmpfs, copied at the end)
candump -r 16777216 -L vcan0 > /tmp/lockstep.candump &
dump=$!
pair "" "$MODEL" "$CTRL_SETS"
sleep 0.2
kill $dump; wait $dump 2>/dev/null
cp /tmp/lockstep.candump /share/lockstep.candump; rm -f /tmp/lockstep.candump

# 2b. the product model in lockstep over vcan0 against its own in-process reference, with an
#     error frame (class controller problem) on the bus during the run
pair product_ "$PRODUCT" "$CTRL_SETS_PRODUCT" 0x04

# 3. real time over vcan0 at the RT_SETS rate, on the 15 s sweep (EMU_SETS): first its reference,
#    the in-process run of that configuration (what a lockstep run over vcan0 gives, bit for
#    bit: step 2's pairs show it, at 1.3 s of the guest's CPU instead of ~15), then the rig on
#    the wall clock (commands due one sample after the one they answer, as in lockstep) with the
#    controller stepping on each RIG_SYNC (SCHED_FIFO), then with the controller on its timerfd
$EMU run --model "$MODEL" $EMU_SETS $RT_SETS --transport can-inproc --out /share/rtref --quiet \
    > /share/rtref.out 2> /share/rtref.err
step rtref $?
$CTRL --can vcan0 --mode lockstep --rt on --exit-on-last $CTRL_SETS_RT > /share/realtime_ctrl.json 2> /share/realtime_ctrl.err &
ctrl=$!
$EMU run --model "$MODEL" $EMU_SETS $RT_SETS --can vcan0 --can-realtime --can-sync-us "$RT_SYNC_US" \
    --can-log /share/realtime.csv --out /share/realtime --quiet > /share/realtime.out 2> /share/realtime.err
rc=$?; step realtime_emu $rc
reap $ctrl $rc
step realtime_ctrl $?
# ... and with the controller on its own timerfd clock (fixed-rate mode, newest sample), its
#     ticks phase-locked RT_ALIGN_US after the first sample
$CTRL --can vcan0 --mode fixed --align-us "$RT_ALIGN_US" --exit-on-last $CTRL_SETS_RT > /share/rtfixed_ctrl.json 2> /share/rtfixed_ctrl.err &
ctrl=$!
#    (a lost controller is held and counted, not the end of the run: under TCG on a shared
#    host the guest stalls for 100 ms now and then, and the rig lost this controller at 1.7,
#    6.9 and 16.1 s in three of about six runs; test_vcan reports the losses)
$EMU run --model "$MODEL" $EMU_SETS $RT_SETS --can vcan0 --can-realtime --can-sync-us "$RT_SYNC_US" \
    --on-controller-loss hold --out /share/rtfixed --quiet > /share/rtfixed.out 2> /share/rtfixed.err
rc=$?; step rtfixed_emu $rc
reap $ctrl $rc
step rtfixed_ctrl $?

# 4. injected faults: a lockstep controller alone, fed by cansend
candump -r 16777216 -L vcan0 > /share/inject.candump &
dump=$!
$CTRL --can vcan0 --mode lockstep $CTRL_SETS > /share/inject_ctrl.json 2> /share/inject_ctrl.err &
ctrl=$!
sleep 1
. /share/inject.sh
sleep 0.5
reap $ctrl 1   # SIGTERM: it writes its report and ends
step inject_ctrl $?
# its last CTRL_COUNTERS burst (sent as it ends) is queued on candump's socket; candump
# must run once to read it before its SIGTERM, or the test sees the counters of two steps
# before (seen twice at host load 9-11, the guest at 0.1-0.2 of real time, after 0.2 s)
sleep 1
kill $dump; wait $dump 2>/dev/null

/usr/bin/ip -s -d link show vcan0 > /share/vcan0_stats.txt 2>&1

# 4b. the configuration over vcan0 (tests/can/vcan_config.py: its own satmd-ctrl, five times):
#     every table entry written and read back, refusals, save -> restart -> same, corrupt ->
#     defaults, writes off / wrong sender refused, and ./satmd config|set --can command lines
if [ -f "$ROOT/tests/can/vcan_config.py" ]; then
  # (its own session: bounded at 240 s, ~25 s when it passes, with its controllers)
  (cd "$ROOT" && exec setsid python3 tests/can/vcan_config.py --ctrl "$CTRL" --satmd ./satmd \
      --dir /tmp/cfg --out /share/config.json ${SLOW_FSYNC:+--slow-fsync "$SLOW_FSYNC"}) \
      > /share/config.out 2>&1 &
  reap -g $! 0 240
  step config $?
fi

# 5. ./satmd live --can vcan0: the live loop over CAN in its namespace (vcan0 moved in and back),
#    ./satmd analyze --follow beside it, w changed half-way by an OP_PARAM sent over vcan0
mkdir -p /run
(cd "$ROOT" && exec ./satmd live --can vcan0 --duration "$LIVE_S" --spy off --out /share/live \
    --set controller.w_per_s="$LIVE_W0" > /share/live.out 2> /share/live.err) &
live=$!
NS="/usr/bin/ip netns exec satmd-live"   # iproute2 (busybox sh prefers its own ip applet)
# vcan0 up in the namespace (moved in, it is down until live sets it up: candump on a down
# link ends at once with "Network is down")
for i in $(seq 1 200); do $NS /usr/bin/ip link show vcan0 2>/dev/null | grep -q ',UP' && break; sleep 0.1; done
$NS candump -r 16777216 -L vcan0 > /tmp/live.candump &
dump=$!
# the rig starts after the controller (python start-up): its first RIG_SYNC tells
for i in $(seq 1 600); do grep -q ' 104#' /tmp/live.candump && break; sleep 0.1; done
# The follower runs at nice -10: on the guest's one emulated CPU the real-time rig leaves a
# process at the default priority too little time to start (its imports took > 12 s, and it
# missed the run), which no real machine sees; busybox has no nice: a shell renices itself
# (not a python start, which costs the emulated CPU a second) and execs the command
(cd "$ROOT" && export PYTHONUNBUFFERED=1 && exec sh -c 'renice -n -10 -p $$ >/dev/null && exec "$@"' sh \
    ./satmd analyze --follow --json --span 2 --spans 5 --idle 8 \
    > /share/live_follow.json 2> /share/live_follow.err) &
follow=$!
# the change once the follower has printed its first span (its start-up under the guest's
# emulated CPU takes 5-15 s; in rig time its first span ends at ~5 s, idle or loaded), at the
# latest after 180 polls (the bound of the 20 and 30 s runs of before, kept for the 16 s one:
# it bounds the follower's start, which does not shrink with the run; each poll takes 0.1 s
# and more, 0.25 s at host load 11-13, where the follower printed 46 s after the rig's first
# RIG_SYNC)
wait_s=$(awk -v s="$LIVE_S" 'BEGIN { print (s > 20 ? int(s * 9) : 180) }')
for i in $(seq 1 "$wait_s"); do [ -s /share/live_follow.json ] && break; sleep 0.1; done
sleep 0.5
$NS cansend vcan0 "$LIVE_SET_FRAME"
step live_set $?
# bounded: a loop that has not ended by itself 5 run lengths + 60 s after the change is
# stopped (SIGTERM: live stops rig, controller and logger and gives vcan0 back), live --stop
# for what is left. Not tighter: on a host at load 9-10 the guest's rig ran at 0.25 s per s
# and a 40 s loop was still going 160 s after the change (it passes at ~45 s when idle)
reap $live 0 $(awk -v s="$LIVE_S" 'BEGIN { print int(s * 5) + 60 }')
rc=$?
[ -e /run/netns/satmd-live ] && (cd "$ROOT" && ./satmd live --stop) >> /share/live.err 2>&1
step live $rc
for i in $(seq 1 100); do kill -0 $follow 2>/dev/null || break; sleep 0.1; done  # follow: up to 10 s more
kill $follow 2>/dev/null; wait $follow
step live_follow $?
kill $dump 2>/dev/null; wait $dump 2>/dev/null
cp /tmp/live.candump /share/live.candump
/usr/bin/ip link show vcan0 > /share/live_vcan0_after.txt 2>&1
step live_vcan0_back $?

# 6. the dashboard over CAN, split as for a loop on a bench PC: in the guest only the loop
#    (./satmd live --can vcan0) and its bridge, served by `./satmd dashboard --serve-bridge`
#    on eth0 (qemu's forwarded port: vm.sh run --hostfwd, restrict=on); the page's server
#    (`./satmd dashboard --remote`) and the browser on the host (tests/can/vcan_dashboard.py),
#    which touches /share/dash_done when it has seen what it needs. On the guest's one
#    emulated CPU the real-time loop leaves too little for the web server as well (that
#    layout starved the rig at nice -10 and took over 90 s to connect at 0)
if [ -n "${DASH_PORT:-}" ]; then
  mkdir -p /run   # (ip netns add: /run/netns)
  # (python -m satmd_tools.live.dashboard: `./satmd dashboard` without the CLI's other imports,
  # whose start costs the emulated CPU tens of seconds)
  # (at nice 5: on the one CPU the rig, a normal process, comes before the page's bridge;
  # busybox has no nice: renice, as for the follower)
  (cd "$ROOT" && export PYTHONPATH="$ROOT/tools" && exec sh -c 'renice -n 5 -p $$ >/dev/null && exec "$@"' sh \
      python3 -m satmd_tools.live.dashboard \
      --serve-bridge "10.0.2.15:$DASH_PORT" > /share/dash_bridge.out 2> /share/dash_bridge.err) &
  dserver=$!
  for i in $(seq 1 1200); do grep -q 'bridge for a remote page' /share/dash_bridge.out 2>/dev/null && break; sleep 0.1; done
  (cd "$ROOT" && exec ./satmd live --can vcan0 --duration "$DASH_S" --spy off \
      --out /tmp/dash --set controller.w_per_s="$LIVE_W0" $DASH_SETS > /share/dash_live.out 2> /share/dash_live.err) &
  dlive=$!
  cut -d' ' -f1 /proc/uptime > /share/dash_started
  for i in $(seq 1 $((DASH_S * 10))); do
    [ -e /share/dash_done ] && break
    kill -0 $dlive 2>/dev/null || break
    sleep 0.1
  done
  cut -d' ' -f1 /proc/uptime > /share/dash_ended
  (cat /proc/loadavg; top -bn1) > /share/dash_top.txt 2>&1  # what else ran in the guest
  # SIGTERM to the loop's owner, as `live --stop` sends it (without a second CLI start, which
  # costs the starved guest tens of seconds); live --stop only for what is left after 60 s
  kill -TERM $dlive 2>/dev/null
  reap $dlive 0 60
  step dash_live $?
  rc=0
  if [ -e /run/netns/satmd-live ]; then
    (cd "$ROOT" && ./satmd live --stop --stop-timeout 30) > /share/dash_stop.out 2>&1; rc=$?
  fi
  step dash_stop $rc
  # its log in tmpfs (not over 9p beside the loop); what the test reads copied
  mkdir -p /share/dash && cp /tmp/dash/*.json /tmp/dash/*.err /share/dash/ 2>/dev/null
  reap $dserver 1
  /usr/bin/ip link show vcan0 > /share/dash_vcan0_after.txt 2>&1
  step dash_vcan0_back $?
fi
exit 0
