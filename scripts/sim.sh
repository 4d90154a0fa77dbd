#!/usr/bin/env bash
# Run the whole navigation graph against the simulated robot (launch/sim.launch) until the
# track is done, and print the summary (track length, time, cross-track error vs ground
# truth, finished or not).
#
#   ./scripts/sim.sh                                  # the authors' straight field line
#   ./scripts/sim.sh speedup:=5 seed:=3
#   ./scripts/sim.sh track:=$PWD/data/field-data/tracks/slinger8.csv gui:=true
#   ./scripts/sim.sh twin:=field                     # the calibrated twin (docs/twin.md)
#   ./scripts/sim.sh start_yaw_rad:=1.5708 k1:=1 k2:=1 k3:=1
#   ./scripts/sim.sh gps_events:="[{type: no_fix, start_s: 15, duration_s: 5}]"
#   ./scripts/sim.sh summary_file:=/tmp/run.yaml bag:=/tmp/run.bag
#   ./scripts/sim.sh --help                          # this text and sim.launch's arguments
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

LAUNCH="$REPO/catkin_ws/src/p2p_nav/launch/sim.launch"
# --help: this header and sim.launch's arguments; a name:=value whose name sim.launch does
# not have (roslaunch would ignore it silently) is refused with the valid names.
check_args() {
/usr/bin/python3 - "$LAUNCH" "$0" "$@" <<'EOF'
import difflib
import sys
import xml.etree.ElementTree as ET

launch, script, args = sys.argv[1], sys.argv[2], sys.argv[3:]
decl = {a.get('name'): a for a in ET.parse(launch).getroot().iter('arg')
        if a.get('value') is None}
if any(a in ('-h', '--help') for a in args):
    with open(script) as f:
        lines = f.read().splitlines()[1:]
    for line in lines:
        if not line.startswith('#'):
            break
        print(line[2:])
    print('\nArguments (sim.launch; name:=value):')
    for name, a in sorted(decl.items()):
        default = a.get('default')
        shown = '' if default is None else f' [{default}]' if len(default) < 40 else ' [...]'
        print(f'  {name}{shown}: {a.get("doc", "")}')
    sys.exit(3)
for a in args:
    if a.startswith('-'):
        continue                            # roslaunch's own options (--screen, -v, ...)
    name = a.split(':=', 1)[0] if ':=' in a else None
    if name is None or name.startswith('_'):
        print(f'sim.sh: {a!r} is not a name:=value argument (see --help)', file=sys.stderr)
        sys.exit(2)
    if name not in decl:
        near = difflib.get_close_matches(name, decl, n=1)
        hint = f' (did you mean {near[0]}?)' if near else ''
        print(f'sim.sh: unknown argument {name!r}{hint}; sim.launch takes: '
              f'{", ".join(sorted(decl))}', file=sys.stderr)
        sys.exit(2)
EOF
}
wants_help=0
for a in "$@"; do case "$a" in -h|--help) wants_help=1 ;; esac; done
if [ "$wants_help" = 1 ] && [ ! -x /usr/bin/python3 ]; then
  # a machine not set up yet: the header only (no Python to read sim.launch with)
  sed -n '2,/^[^#]/s/^# \{0,1\}//p' "$0"
  echo "Run ./scripts/setup.sh, then --help again, for the list of sim.launch's arguments."
  exit 0
fi
[ "$wants_help" = 1 ] || "$REPO/scripts/setup.sh" --if-needed
set +e
check_args "$@"
rc=$?
set -e
case $rc in 0) ;; 3) exit 0 ;; *) exit "$rc" ;; esac

# devel/setup.bash, and ROS over loopback unless ROS_IP/ROS_HOSTNAME/ROS_MASTER_URI are yours
# shellcheck disable=SC1091
. "$REPO/scripts/ros_env.sh"

summary=""
for a in "$@"; do
  case "$a" in summary_file:=none) ;; summary_file:=*) summary="${a#summary_file:=}" ;; esac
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

[ -n "$tmp" ] || tmp="$(mktemp -d -t p2p-sim.XXXXXX)"
launch_log="$tmp/launch.log"
# the screen output is kept to say, at the end, why a run did not end normally
# shellcheck disable=SC1091
. "$REPO/scripts/launch_run.sh"
p2p_launch_run sim "$launch_log" "$summary" sim.launch "${args[@]}" || exit $?
[ "$summary" != "$tmp/summary.yaml" ] && echo "[sim] summary written to $summary"
/usr/bin/python3 - "$summary" <<'EOF'
import sys
import yaml
with open(sys.argv[1]) as f:
    s = yaml.safe_load(f)
ok = bool(s.get('finished')) and s.get('stopped_after_end') is True
c = s.get('cross_track') or {}
fig = (f", max {c['max_abs_error_m']:.3f} m, RMS {c['rms_error_m']:.3f} m"
       if 'max_abs_error_m' in c else '')
print('[sim] verdict: ' + (f'track finished{fig}' if ok else
      f"NOT finished ({s.get('reason')}, stopped_after_end {s.get('stopped_after_end')})"
      f"{fig}"))
sys.exit(0 if ok else 1)
EOF
