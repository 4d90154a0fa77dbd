# shellcheck shell=bash
# One roslaunch run of a sim script (sim.sh, fleet_sim.sh): source it, then
#
#   p2p_launch_run TAG LOG SUMMARY LAUNCH_FILE [ARGS...] || exit $?
#
# runs `roslaunch p2p_nav LAUNCH_FILE ARGS...` with its screen output shown and kept in LOG
# (tee -i: Ctrl-C must not close the pipe under roslaunch's shutdown; unbuffered: the
# nodes' lines come as they are written). When the run wrote no SUMMARY it did not end
# normally: says so with roslaunch's exit status and the nodes' first FATAL lines (a
# node's FATAL at start never reaches /rosout), prefixed [TAG], and returns 2.
p2p_launch_run() {
  local tag="$1" log="$2" summary="$3" launch="$4" rc
  shift 4
  set +e
  PYTHONUNBUFFERED=1 roslaunch p2p_nav "$launch" "$@" 2>&1 | tee -i "$log"
  rc=${PIPESTATUS[0]}
  set -e
  if [ ! -s "$summary" ]; then
    echo "[$tag] no summary was written (roslaunch exit status $rc): the run did not end normally" >&2
    sed 's/\x1b\[[0-9;]*m//g' "$log" | grep -a '^\[FATAL\]' \
      | sed "s/^\[FATAL\] \[[0-9., ]*\]: /[$tag] FATAL: /" | head -n 3 >&2 || true
    return 2
  fi
  return 0
}
