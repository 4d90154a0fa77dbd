#!/usr/bin/env bash
# Run a fleet of N simulated robots (launch/fleet.launch) until every robot has ended its
# track, and print the fleet table (per robot: finished, time, max and RMS cross-track
# error; the real-time factor achieved).
#
#   ./scripts/fleet_sim.sh 4                          # 4 robots on parallel field lines
#   ./scripts/fleet_sim.sh 3 speedup:=3 gui:=true
#   ./scripts/fleet_sim.sh 2 tracks:="$PWD/a.csv $PWD/b.csv"
#   ./scripts/fleet_sim.sh 8 summary_file:=/tmp/fleet.yaml
#   ./scripts/fleet_sim.sh --help                    # this text and fleet.launch's arguments
#
# The other arguments are fleet.launch's (roslaunch name:=value). Sets the workspace up
# first (./scripts/setup.sh --if-needed). ROS talks over 127.0.0.1 (master
# http://127.0.0.1:11311) unless you set ROS_IP, ROS_HOSTNAME or ROS_MASTER_URI
# (scripts/ros_env.sh); roslaunch starts a roscore when none runs at $ROS_MASTER_URI.
# Exit status: 0 when every robot finished its track, 1 when one did not, 2 when no fleet
# summary was written (the launch failed or was interrupted).
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# ROS lives in the system Python: never let another python3 on PATH shadow it.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
LAUNCH="$REPO/catkin_ws/src/p2p_nav/launch/fleet.launch"

usage() {
  sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0" | sed '$d'
  if [ -x /usr/bin/python3 ]; then
    echo; echo 'Arguments (fleet.launch; name:=value):'
    /usr/bin/python3 - "$LAUNCH" <<'EOF'
import sys
import xml.etree.ElementTree as ET
for a in ET.parse(sys.argv[1]).getroot().iter('arg'):
    if a.get('value') is None and a.get('name') != 'n':
        d = a.get('default') or ''
        print(f"  {a.get('name')}{f' [{d}]' if len(d) < 40 else ' [...]'}: {a.get('doc', '')}")
EOF
  fi
}
case "${1:-}" in
  -h|--help) usage; exit 0 ;;
  ''|*[!0-9]*) echo "fleet_sim.sh: the first argument is the number of robots N (see --help)" >&2
               exit 2 ;;
esac
n="$1"; shift
for a in "$@"; do
  case "$a" in
    n:=*) echo "fleet_sim.sh: give N as the first argument, not n:=" >&2; exit 2 ;;
    -*|*:=*) ;;
    *) echo "fleet_sim.sh: '$a' is not a name:=value argument (see --help)" >&2; exit 2 ;;
  esac
done
"$REPO/scripts/setup.sh" --if-needed
# devel/setup.bash, and ROS over loopback unless ROS_IP/ROS_HOSTNAME/ROS_MASTER_URI are yours
# shellcheck disable=SC1091
. "$REPO/scripts/ros_env.sh"

summary=""
for a in "$@"; do
  case "$a" in summary_file:=none) ;; summary_file:=*) summary="${a#summary_file:=}" ;; esac
done
args=("n:=$n" "$@")
tmp="$(mktemp -d -t p2p-fleet.XXXXXX)"
cleanup() { rm -rf "$tmp"; }
trap cleanup EXIT
if [ -z "$summary" ]; then
  summary="$tmp/fleet.yaml"
  args+=("summary_file:=$summary")
fi
rm -f "$summary"

# shellcheck disable=SC1091
. "$REPO/scripts/launch_run.sh"
p2p_launch_run fleet "$tmp/launch.log" "$summary" fleet.launch "${args[@]}" || exit $?
[ "$summary" != "$tmp/fleet.yaml" ] && echo "[fleet] summary written to $summary"
/usr/bin/python3 - "$summary" <<'EOF'
import sys
import yaml
with open(sys.argv[1]) as f:
    s = yaml.safe_load(f)
print(f"[fleet] verdict: {s['finished']} of {s['robots']} robots finished, real-time factor "
      f"{s['real_time_factor']} (speedup {s['speedup']:g}); max {s['max_m_range']} m, "
      f"RMS {s['rms_m_range']} m")
sys.exit(0 if s['all_finished'] else 1)
EOF
