#!/usr/bin/env bash
# Run every test tier of the p2p_nav workspace:
#   1. unit   ROS-free pytest suites (catkin_ws/src/*/test/test_*.py), no master needed
#   2. ros    every rostest (catkin_ws/src/*/test/*.test), each with its own master
# Usage: ./scripts/test.sh [unit|ros|all] [PATTERN]
#   PATTERN selects rostest files whose path contains it (and is passed to pytest -k).
# Exits non-zero on any failure, and when a tier finds no test at all.
set -euo pipefail
REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="$REPO/catkin_ws"
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
TIER="${1:-all}"
PATTERN="${2:-}"
case "$TIER" in unit|ros|all) ;; *) echo "usage: $0 [unit|ros|all] [PATTERN]" >&2; exit 2;; esac

# Set up (install + build) when the workspace is not built, or its build inputs or
# dependencies (package.xml, requirements) changed since the last setup.
"$REPO/scripts/setup.sh" --if-needed
# devel/setup.bash, PATH, and ROS over loopback unless ROS_IP/ROS_HOSTNAME/ROS_MASTER_URI
# are yours (a hostname that does not resolve would fail every rostest)
# shellcheck disable=SC1091
. "$REPO/scripts/ros_env.sh"
export PYTHONDONTWRITEBYTECODE=1
LOGDIR="$WS/build/test_logs"
mkdir -p "$LOGDIR"
fail=0
passed_total=0
failed_total=0

if [ "$TIER" != ros ]; then
  echo "=== unit tests (pytest)"
  args=(-q -p no:cacheprovider)
  [ -n "$PATTERN" ] && args+=(-k "$PATTERN")
  set +e
  (cd "$REPO" && /usr/bin/python3 -m pytest "${args[@]}")
  rc=$?
  set -e
  case $rc in
    0) passed_total=$((passed_total + 1)) ;;
    5) echo "ERROR: pytest found no unit tests"; failed_total=$((failed_total + 1)); fail=1 ;;
    *) failed_total=$((failed_total + 1)); fail=1 ;;
  esac
fi

if [ "$TIER" != unit ]; then
  echo "=== launch file checks (roslaunch-check)"
  CHECK="$(rospack find roslaunch)/scripts/roslaunch-check"
  mapfile -t LAUNCHES < <(find -L "$WS/src" -path '*/launch/*.launch' -not -path '*/build/*' | sort | grep -F -- "$PATTERN")
  for f in "${LAUNCHES[@]}"; do
    name="${f#"$WS/src/"}"
    log="$LOGDIR/roslaunch-check__$(basename "$f" .launch).log"
    # -t: test dependencies count; -i: required args (e.g. waypoint_file) may stay unset.
    args=()
    # robot.launch's real-IMU branch needs razor_imu_9dof (not in Debian): check the dry run
    # (teach.launch includes it).
    # fleet_robots.launch is fleet.launch's inner level: its track_dir has no default.
    case "$(basename "$f")" in
      robot.launch|teach.launch) args=(dry_run:=true) ;;
      fleet_robots.launch) args=(track_dir:=/tmp/p2p_fleet_check) ;;
    esac
    if "$CHECK" -t -i -o "$LOGDIR/roslaunch-check_$(basename "$f" .launch).xml" "$f" "${args[@]}" > "$log" 2>&1; then
      printf '  PASS %-45s\n' "$name"
      passed_total=$((passed_total + 1))
    else
      printf '  FAIL %-45s (log: %s)\n' "$name" "$log"
      tail -20 "$log"
      failed_total=$((failed_total + 1)); fail=1
    fi
  done

  echo "=== graph tests (rostest)"
  mapfile -t TESTS < <(cd "$WS/src" && find -L . -path '*/test/*.test' -not -path './*/build/*' | sort | grep -F -- "$PATTERN")
  if [ "${#TESTS[@]}" -eq 0 ]; then
    echo "ERROR: no rostest files found${PATTERN:+ matching '$PATTERN'}"
    failed_total=$((failed_total + 1)); fail=1
  fi
  for t in "${TESTS[@]}"; do
    pkg="${t#./}"; pkg="${pkg%%/*}"
    file="$(basename "$t")"
    log="$LOGDIR/${pkg}__${file%.test}.log"
    start=$(date +%s)
    if rostest "$pkg" "$file" > "$log" 2>&1; then
      printf '  PASS %-45s %4ss\n' "$pkg/$file" "$(( $(date +%s) - start ))"
      passed_total=$((passed_total + 1))
      # rosunit counts a skipped test as passed: show the reason the checker printed
      results="${ROS_HOME:-$HOME/.ros}/test_results/$pkg"
      for n in $(grep -ao "\[$pkg\.rosunit-[^/]*/" "$log" | sed "s/^\[$pkg\.rosunit-//; s/\/\$//" | sort -u); do
        grep -aho 'SKIPPED: [^]<]*' "$results/rosunit-$n.xml" 2>/dev/null | sed 's/^/         /' || true
      done
    else
      printf '  FAIL %-45s %4ss  (log: %s)\n' "$pkg/$file" "$(( $(date +%s) - start ))" "$log"
      sed -n '/SUMMARY/,$p' "$log" | head -40
      # each failed test and the first line of its message (the assertion's own words)
      grep -aE -A1 '\]\[(FAILURE|ERROR)\]' "$log" | cut -c1-600 | head -20 || true
      grep -E 'FAIL|ERROR|Error|Traceback|assert' "$log" | head -30 || true
      failed_total=$((failed_total + 1)); fail=1
    fi
  done
fi
echo "suites: $passed_total passed, $failed_total failed"
exit $fail
