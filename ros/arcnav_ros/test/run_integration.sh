#!/usr/bin/env bash
# ROS integration test of arcnav_ros: a real roscore on a free port, then sim.launch (bridge +
# node, recorded with rosbag), observed by arcnav_ros_check.
#   run_integration.sh reach_goal|odometry_loss|bad_depth|future_odometry|realistic|d455 <ros_ws> <out dir>
# future_odometry: from 4 s on the bridge stamps its odometry 3600 s ahead; the node must reject
# it (logging future_stamp) and come to rest on stale_odometry, as when the odometry stops.
# realistic: reach_goal with the simulator's realistic sensing (D455 stereo model, drifting and
# delayed VIO odometry); d455: the same with the vehicle's history.no_return_policy unknown
# (config/sim_d455.yaml). Both must reach the goal without a collision, like reach_goal.
# Exit 0 on pass. Every process it starts is stopped on exit (by its pid).
set -uo pipefail

scenario=$1
ws=$(cd "$2" && pwd)  # absolute: roslaunch runs the nodes in ROS_HOME
out=$3
rm -rf "$out"
mkdir -p "$out"
# shellcheck disable=SC1091
source "$ws/setup.sh"
py=/usr/bin/python3

port=$($py -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export ROS_MASTER_URI=http://127.0.0.1:$port
export ROS_HOSTNAME=127.0.0.1
unset ROS_IP
export ROS_HOME=$out/ros_home
export ROS_LOG_DIR=$out/log
mkdir -p "$ROS_HOME" "$ROS_LOG_DIR"

pids=()
cleanup() {
  for pid in "${pids[@]}"; do
    kill -INT "$pid" 2>/dev/null
  done
  for _ in $(seq 50); do
    alive=0
    for pid in "${pids[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [[ $alive == 0 ]] && break
    sleep 0.1
  done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null; done
}
trap cleanup EXIT

# setsid: roscore and roslaunch run in their own process groups, so that their children
# (rosmaster, rosout, nodes) go with them.
setsid roscore -p "$port" >"$out/roscore.log" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  $py -c 'import rosgraph, sys; sys.exit(0 if rosgraph.is_master_online() else 1)' 2>/dev/null && break
  sleep 0.2
done
if ! $py -c 'import rosgraph, sys; sys.exit(0 if rosgraph.is_master_online() else 1)'; then
  echo "FAIL: roscore did not come up on port $port"; cat "$out/roscore.log"; exit 1
fi
echo "roscore up at $ROS_MASTER_URI"

args=(record:=true bag:="$out/flight.bag" max_sim_time_s:=45 required:=true ${ARCNAV_ROS_LAUNCH_ARGS:-})
timeout_s=90
check_mode=$scenario
# Lines the launch log must hold (grep basic regular expressions): the flight is the one the
# scenario names.
expect_log=()
case $scenario in
  reach_goal) ;;
  odometry_loss) args+=(odometry_stop_after_s:=4.0 max_sim_time_s:=20); timeout_s=60 ;;
  bad_depth) args+=(bad_depth_after_s:=4.0 max_sim_time_s:=20); timeout_s=60 ;;
  future_odometry)
    args+=(future_odometry_after_s:=4.0 max_sim_time_s:=20); timeout_s=60
    # 3600 s ahead of the bridge's clock, which the node's may trail by a tick: 3599.99.
    expect_log=("odometry rejected (future_stamp): stamp 3\(599\.9\|600\)") ;;
  realistic)
    args+=(sensing:=realistic); check_mode=reach_goal
    expect_log=("realistic sensing" "pixels without a return are free_to_range") ;;
  d455)
    args+=(config:="$ws/share/arcnav_ros/config/sim_d455.yaml"); check_mode=reach_goal
    expect_log=("realistic sensing" "pixels without a return are unknown") ;;
  *) echo "unknown scenario $scenario"; exit 2 ;;
esac
setsid roslaunch --wait arcnav_ros sim.launch "${args[@]}" >"$out/launch.log" 2>&1 &
launch_pid=$!
pids=("$launch_pid" "${pids[@]}")

start=$(date +%s)
"$ws/lib/arcnav_ros/arcnav_ros_check" "$check_mode" "$timeout_s" >"$out/check.log" 2>&1 &
check_pid=$!
pids+=("$check_pid")
# Wait for the observer; if the launch dies first (a node failed), give it 3 s, then stop it.
launch_dead_at=""
while kill -0 "$check_pid" 2>/dev/null; do
  if [[ -z "$launch_dead_at" ]] && ! kill -0 "$launch_pid" 2>/dev/null; then launch_dead_at=$(date +%s); fi
  if [[ -n "$launch_dead_at" && $(( $(date +%s) - launch_dead_at )) -ge 3 ]]; then
    echo "the launch ended before the check did"; kill -INT "$check_pid" 2>/dev/null; break
  fi
  if [[ $(( $(date +%s) - start )) -gt $((timeout_s + 10)) ]]; then kill -INT "$check_pid" 2>/dev/null; break; fi
  sleep 0.2
done
wait "$check_pid"
rc=$?
cat "$out/check.log"
echo "scenario $scenario: rc=$rc after $(( $(date +%s) - start )) s wall"
grep -E "arcnav_sim_bridge: (success|collision|timeout|diverged|odometry stopped)|stale_odometry|committed stop" \
  "$out/launch.log" | head -5

# Let the bag close cleanly, then check that it holds the flight.
kill -INT "$launch_pid" 2>/dev/null
for _ in $(seq 100); do kill -0 "$launch_pid" 2>/dev/null || break; sleep 0.1; done
# (after the launch ended: the nodes' output reaches the log when they exit)
for line in "${expect_log[@]}"; do
  if ! grep -q "$line" "$out/launch.log"; then
    echo "FAIL: the launch log does not say '$line'"; rc=1
  fi
done
if [[ $rc == 0 ]]; then
  bag=$(ls "$out"/flight*.bag 2>/dev/null | head -1)
  if [[ -z "$bag" ]]; then
    echo "FAIL: no rosbag recorded"; tail -20 "$out/launch.log"; exit 1
  fi
  info=$(rosbag info "$bag" 2>&1)
  echo "$info" | grep -E "duration|messages|/arcnav/reference|/odometry|/depth/image" | head -8
  for topic in /arcnav/reference /odometry /depth/image; do
    echo "$info" | grep -q "$topic" || { echo "FAIL: $topic not in the bag"; exit 1; }
  done
else
  echo "---- launch log (tail) ----"; tail -40 "$out/launch.log"
fi
exit $rc
