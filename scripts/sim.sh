#!/usr/bin/env bash
# Run the whole navigation graph against the simulated robot (launch/sim.launch) until the
# track is done, and print the summary (track length, time, cross-track error vs ground
# truth, finished or not).
#
#   ./scripts/sim.sh                                  # the authors' straight field line
#   ./scripts/sim.sh speedup:=5 seed:=3
#   ./scripts/sim.sh track:=$PWD/data/field-data/tracks/slinger8.csv gui:=true
#   ./scripts/sim.sh start_yaw_rad:=1.5708 k1:=1 k2:=1 k3:=1
#   ./scripts/sim.sh gps_events:="[{type: no_fix, start_s: 15, duration_s: 5}]"
#   ./scripts/sim.sh summary_file:=/tmp/run.yaml bag:=/tmp/run.bag
#
# Arguments are sim.launch's (roslaunch name:=value). Sets the workspace up first
# (./scripts/setup.sh --if-needed). ROS talks over 127.0.0.1 (master
# http://127.0.0.1:11311) unless you set ROS_IP, ROS_HOSTNAME or ROS_MASTER_URI
# (scripts/ros_env.sh). Starts its own roscore when none is running at $ROS_MASTER_URI
# (roslaunch does that).
# Exit status: 0 when the track was finished and the robot stopped at its end, 1 when it
# was not (timeout, stuck, or it kept moving), 2 when no summary was written (the launch
# failed or was interrupted).
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# ROS lives in the system Python: never let another python3 on PATH shadow it.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"

# Set up when the workspace is not built yet or its dependencies changed.
"$REPO/scripts/setup.sh" --if-needed
# devel/setup.bash, and ROS over loopback unless ROS_IP/ROS_HOSTNAME/ROS_MASTER_URI are yours
# shellcheck disable=SC1091
. "$REPO/scripts/ros_env.sh"

summary=""
for a in "$@"; do
  case "$a" in summary_file:=*) summary="${a#summary_file:=}" ;; esac
done
args=("$@")
tmp=""
if [ -z "$summary" ]; then
  tmp="$(mktemp -d -t p2p-sim.XXXXXX)"
  summary="$tmp/summary.yaml"
  args+=("summary_file:=$summary")
fi
cleanup() { [ -n "$tmp" ] && rm -rf "$tmp"; return 0; }
trap cleanup EXIT
rm -f "$summary"

set +e
roslaunch p2p_nav sim.launch "${args[@]}"
rc=$?
set -e

if [ ! -s "$summary" ]; then
  echo "[sim] no summary was written (roslaunch exit status $rc): the run did not end normally" >&2
  exit 2
fi
echo "[sim] summary ($summary):"
sed 's/^/  /' "$summary"
/usr/bin/python3 - "$summary" <<'EOF'
import sys
import yaml
with open(sys.argv[1]) as f:
    s = yaml.safe_load(f)
ok = bool(s.get('finished')) and s.get('stopped_after_end') is True
print('[sim] verdict: ' + ('track finished' if ok else
      f"NOT finished ({s.get('reason')}, stopped_after_end {s.get('stopped_after_end')})"))
sys.exit(0 if ok else 1)
EOF
