#!/usr/bin/env bash
# ctest ros.integration: `gvio ros` on a real ROS 1 graph (docs/ros.md). No mocked ROS:
#   rosmaster --core on a free port, the node, `rosbag play` of a simulated bag
#   (`gvio sim --format rosbag`) and `rosbag record` of the node's /gvio/odometry.
# Checks:
#   1. at 1x (ros.covariance=false): the recorded odometry's ATE against the truth is within 1 cm of `gvio run`'s on
#      the same bag, and every stereo frame of the bag is accounted for (processed or counted
#      as dropped); one odometry message per posed frame;
#   2. bad messages (unsupported encoding, wrong size, truncated data, NaN IMU, IMU stamp
#      going back) are logged with what is wrong, counted in report.json, and the node goes on;
#      Ctrl-C (SIGINT) writes trajectory.txt and report.json, exit 0;
#   3. at 2x, started by ros/gvio.launch (roslaunch) with ros.covariance=true, played twice (the
#      second pass jumps back in time by the bag's length): the node resets its input and
#      restarts the estimator, both passes are accounted for, every odometry message has a
#      covariance, and the first pass's recorded odometry is again within 1 cm of `gvio run`.
# The latencies and drops are printed (docs/ros.md quotes them); no timing is asserted.
# Exit 77 (skipped) only where the ROS 1 tools are not installed.
# Usage: ros_integration_test.sh GVIO_EXE WORK_DIR
set -uo pipefail
GVIO=$(readlink -f "$1")
WORK=$2
HERE=$(cd "$(dirname "$0")" && pwd)
SRC=$(cd "$HERE/../../.." && pwd)
PY=/usr/bin/python3  # Debian's, where python3-rosbag and python3-rospy live
skip() { echo "SKIP: $*"; exit 77; }
fail() { echo "FAIL: $*"; exit 1; }

for t in rosmaster rosbag rostopic; do
  command -v "$t" >/dev/null 2>&1 ||
    skip "$t is not installed (scripts/setup.sh installs python3-rosmaster python3-rosbag python3-rostopic)"
done
"$PY" -c "import rosbag, rospy, nav_msgs.msg, sensor_msgs.msg" 2>/dev/null ||
  skip "Debian's python3-rosbag/python3-rospy/python3-nav-msgs/python3-sensor-msgs are missing"

rm -rf "$WORK"
mkdir -p "$WORK"
WORK=$(cd "$WORK" && pwd)
PORT=$("$PY" -c "import socket; s=socket.socket(); s.bind(('127.0.0.1', 0)); print(s.getsockname()[1])")
export ROS_MASTER_URI=http://127.0.0.1:$PORT ROS_HOSTNAME=127.0.0.1 ROS_HOME=$WORK/ros_home
export ROS_LOG_DIR=$WORK/ros_home/log
mkdir -p "$ROS_LOG_DIR"
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -INT "$p" 2>/dev/null; done
  sleep 1
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
}
trap cleanup EXIT

echo "== simulated bag"
"$GVIO" sim --out "$WORK/seq" --duration 8 --seed 3 --format rosbag >"$WORK/sim.log" 2>&1 ||
  { cat "$WORK/sim.log"; fail "gvio sim --format rosbag failed"; }
BAG=$WORK/seq/sequence.bag
N=$("$PY" -c "import rosbag; print(rosbag.Bag('$BAG').get_message_count('/cam0/image_raw'))")
LAST=$("$PY" -c "
import rosbag
print(max(m.header.stamp.to_sec() for _, m, _ in rosbag.Bag('$BAG').read_messages(topics=['/imu0'])))")
echo "bag: $N stereo frames, last IMU stamp $LAST"

echo "== gvio run on the same bag"
"$GVIO" run --dataset "$BAG" --config "$SRC/configs/sim.yaml" --out "$WORK/run" --quiet \
  >"$WORK/run.log" 2>&1 || { cat "$WORK/run.log"; fail "gvio run failed"; }
ate() {  # ate TRAJ -> RMSE (m) against the bag's truth
  "$GVIO" eval --gt "$WORK/run/groundtruth.txt" --est "$1" --json "$1.eval.json" >/dev/null 2>&1 ||
    fail "gvio eval on $1 failed"
  "$PY" -c "import json; print(json.load(open('$1.eval.json'))['ate_rmse_m'])"
}
ATE_RUN=$(ate "$WORK/run/trajectory.txt")
echo "gvio run: ATE $ATE_RUN m"

echo "== rosmaster on port $PORT"
rosmaster --core -p "$PORT" >"$WORK/master.log" 2>&1 &
PIDS+=($!)
for _ in $(seq 100); do rostopic list >/dev/null 2>&1 && break; sleep 0.1; done
rostopic list >/dev/null 2>&1 || { cat "$WORK/master.log"; fail "rosmaster did not start"; }

# start_node NAME OUT [ARGS]: gvio ros in the background (its pid in NODE_PID).
start_node() {
  local name=$1 out=$2
  shift 2
  stdbuf -oL -eL "$GVIO" ros --config "$SRC/configs/sim.yaml" --calibration "$WORK/seq/camchain.yaml" \
    --out "$out" "$@" >"$WORK/$name.log" 2>&1 &
  NODE_PID=$!
  PIDS+=($NODE_PID)
}
# record NAME: rosbag record of the odometry, once it is subscribed (pid in REC_PID).
record() {
  rosbag record -O "$WORK/$1_odom.bag" /gvio/odometry __name:=rec_$1 >"$WORK/$1_record.log" 2>&1 &
  REC_PID=$!
  PIDS+=($REC_PID)
  for _ in $(seq 200); do
    rostopic info /gvio/odometry 2>/dev/null | grep -q "rec_$1" && return 0
    sleep 0.1
  done
  fail "rosbag record did not subscribe to /gvio/odometry"
}
play() {  # play RATE
  kill -0 "$NODE_PID" 2>/dev/null || fail "the node is not running (its log: $WORK/*.log)"
  timeout 300 rosbag play --quiet --wait-for-subscribers -r "$1" "$BAG" \
    --topics /cam0/image_raw /cam1/image_raw /imu0 >>"$WORK/play.log" 2>&1 ||
    fail "rosbag play failed or timed out (did the node subscribe?)"
}
stop() {  # stop PID: SIGINT, wait for the exit; prints the exit code
  kill -INT "$1"
  for _ in $(seq 600); do kill -0 "$1" 2>/dev/null || break; sleep 0.1; done
  kill -0 "$1" 2>/dev/null && fail "pid $1 did not stop within 60 s of SIGINT"
  wait "$1"
}
wait_idle() {  # time for the node to finish what was played (at most max_pending_frames +
  sleep 2     # pipeline.queue_capacity frames, ~0.2 s of work; the accounting checks the rest)
}

echo "== 1x: odometry, bad inputs, Ctrl-C"
start_node a "$WORK/a" --set ros.covariance=false
record a
play 1
wait_idle
"$PY" "$HERE/bad_inputs.py" /cam0/image_raw /imu0 "$LAST" || fail "bad_inputs.py failed"
sleep 1
kill -0 "$NODE_PID" 2>/dev/null || { cat "$WORK/a.log"; fail "the node died on bad input"; }
stop "$NODE_PID"
RC=$?
[ "$RC" -eq 0 ] || { tail -30 "$WORK/a.log"; fail "gvio ros exited $RC after SIGINT (expected 0)"; }
stop "$REC_PID" >/dev/null
[ -s "$WORK/a/trajectory.txt" ] && [ -s "$WORK/a/report.json" ] || fail "no trajectory.txt/report.json after SIGINT"
for msg in "encoding 'yuv422' is not supported" "images of the wrong size" "does not match its header" \
           "NaN/inf" "stamps that do not increase"; do
  grep -q "$msg" "$WORK/a.log" || { cat "$WORK/a.log"; fail "no log line about: $msg"; }
done
read -r REC_A COV_A <<<"$("$PY" "$HERE/odometry_to_tum.py" "$WORK/a_odom.bag" /gvio/odometry "$WORK/a_odom.txt")"
[ "$COV_A" -eq 0 ] || fail "odometry carries a covariance with ros.covariance=false"
ATE_A=$(ate "$WORK/a_odom.txt")

echo "== 2x through ros/gvio.launch, with covariances, played twice (a jump back in time)"
if command -v roslaunch >/dev/null 2>&1; then
  ROS_PACKAGE_PATH=$SRC/ros GVIO_EXE=$GVIO stdbuf -oL -eL roslaunch gvio_ros gvio.launch \
    config:="$SRC/configs/sim.yaml" calibration:="$WORK/seq/camchain.yaml" out:="$WORK/b" \
    set:="[ros.covariance=true]" >"$WORK/b.log" 2>&1 &
  NODE_PID=$!
  PIDS+=($NODE_PID)
else
  echo "(roslaunch not installed: python3-roslaunch; starting the node directly)"
  start_node b "$WORK/b"
fi
record b
play 2
wait_idle
play 2
wait_idle
stop "$NODE_PID"
RC=$?
[ "$RC" -eq 0 ] || { tail -30 "$WORK/b.log"; fail "gvio ros (2x) exited $RC after SIGINT"; }
stop "$REC_PID" >/dev/null
[ -s "$WORK/b/report.json" ] || { tail -30 "$WORK/b.log"; fail "no report.json from the launched node"; }
read -r REC_B COV_B <<<"$("$PY" "$HERE/odometry_to_tum.py" "$WORK/b_odom.bag" /gvio/odometry "$WORK/b_odom.txt")"
[ "$COV_B" -eq "$REC_B" ] && [ "$REC_B" -gt 0 ] ||
  fail "odometry with a covariance: $COV_B of $REC_B messages (ros.covariance=true)"
ATE_B=$(ate "$WORK/b_odom.txt")

"$PY" - "$WORK" "$N" "$ATE_RUN" "$ATE_A" "$REC_A" "$ATE_B" "$REC_B" <<'EOF' || exit 1
import json, sys
work, n, ate_run, ate_a, rec_a, ate_b, rec_b = sys.argv[1], int(sys.argv[2]), *map(float, sys.argv[3:8])
ok = True
def check(cond, what):
    global ok
    print(("ok   " if cond else "FAIL ") + what)
    ok = ok and cond
for name, passes, ate, rec in (("a", 1, ate_a, rec_a), ("b", 2, ate_b, rec_b)):
    r = json.load(open(f"{work}/{name}/report.json"))
    ros = r["ros"]
    lat = ros["latency_ms"] or {}
    print(f"{name}: ATE {ate:.4f} m (gvio run {ate_run:.4f}); frames {ros['frames_paired']} paired, "
          f"{r['frames']['processed']} processed, {ros['frames_dropped']} dropped; latency median "
          f"{lat.get('median', -1):.1f} ms, p95 {lat.get('p95', -1):.1f} ms; resets {ros['time_resets']}")
    check(ate <= ate_run + 0.01, f"{name}: recorded odometry ATE {ate:.4f} <= gvio run's {ate_run:.4f} + 0.01 m")
    check(ros["images_received"][0] >= passes * n and ros["images_received"][1] >= passes * n,
          f"{name}: every image received ({ros['images_received']}, bag {passes} x {n})")
    check(ros["frames_paired"] == passes * n, f"{name}: {passes} x {n} stereo pairs formed ({ros['frames_paired']})")
    check(ros["frames_delivered"] + ros["frames_dropped"] == ros["frames_paired"],
          f"{name}: every pair processed or counted as dropped")
    check(r["frames"]["processed"] == ros["frames_delivered"], f"{name}: processed == delivered")
    check(ros["odometry_published"] == r["frames"]["with_pose"],
          f"{name}: one odometry message per posed frame ({ros['odometry_published']})")
    if passes == 1:
        check(rec == ros["odometry_published"], f"{name}: rosbag record got every odometry message ({int(rec)})")
        check(ros["images_rejected"][0] == 3 and ros["imu_rejected"] == 2,
              f"{name}: bad inputs counted (images {ros['images_rejected']}, imu {ros['imu_rejected']})")
    else:
        check(ros["time_resets"] == 1, f"{name}: the replay's jump back reset the input once")
        check(r["failures"] >= 1, f"{name}: the estimator restarted ({r['failures']} restarts)")
sys.exit(0 if ok else 1)
EOF
echo "PASS"
