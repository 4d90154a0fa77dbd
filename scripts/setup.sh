#!/usr/bin/env bash
# Install what the p2p_nav workspace needs and build it. Idempotent: a second run installs
# nothing and catkin_make rebuilds only what changed.
#
#   ./scripts/setup.sh              install what is missing, then build
#   ./scripts/setup.sh --check      list what is missing (apt and pip) and install nothing;
#                                   exit 0 when nothing is missing, 1 when something is.
#                                   Needs no root.
#   ./scripts/setup.sh --if-needed  set up only when the workspace is not built yet, or a
#                                   package.xml, CMakeLists.txt, setup.py, msg/srv file or
#                                   the dependency list changed since the last setup
#                                   (test.sh, sim.sh and the tools call it so)
#
# What is needed comes from the package.xml files: scripts/deps.py reads them and resolves
# each dependency key with its one table, for the platform, to apt packages or to pinned
# PyPI requirements (scripts/requirements-pip.txt), plus what the platform itself lacks
# (e.g. ros-environment on Debian 13).
#   Debian 12/13 : ROS 1 from Debian's own packages (ROS_DISTRO=Debian), system Python.
#   Ubuntu 20.04 : ROS Noetic from /opt/ros/noetic (its apt repository set up by you).
#
# Environment:
#   P2P_SKIP_INSTALL=1   only build (no apt/pip), e.g. on a machine you manage yourself.
#   P2P_WITH_GUI=0       skip rviz and Xvfb (the screenshot test is then skipped).
set -euo pipefail

REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WS="$REPO/catkin_ws"
# ROS lives in the system Python: never let another python3 on PATH shadow it.
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
PY=/usr/bin/python3
DEPS="$REPO/scripts/deps.py"
STAMP="$WS/devel/.p2p_setup_stamp"

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

MODE=install
case "${1:-}" in
  "") ;;
  --check) MODE=check ;;
  --if-needed) MODE=if-needed ;;
  *) echo "usage: $0 [--check|--if-needed]" >&2; exit 2 ;;
esac

if [ "$MODE" = if-needed ]; then
  if [ -f "$STAMP" ] && [ -f "$WS/devel/setup.bash" ] && [ -z "$(find "$WS/src" "$DEPS" \
        "$REPO/scripts/requirements-pip.txt" \( -name CMakeLists.txt -o -name package.xml \
        -o -name setup.py -o -name '*.srv' -o -name '*.msg' -o -name deps.py \
        -o -name requirements-pip.txt \) -newer "$STAMP" -print -quit)" ]; then
    exit 0
  fi
  MODE=install
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else SUDO="__nosudo__"; fi
fi

apt_install() {
  [ "$SUDO" = "__nosudo__" ] && die "not root and no sudo: install these yourself: $*"
  say "installing $# packages with apt: $*"
  $SUDO apt-get update -qq || die "apt-get update failed (network or sources.list?)"
  local log
  log="$(mktemp -t p2p-apt.XXXXXX.log)"
  if ! DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends \
      "$@" > "$log" 2>&1; then
    tail -20 "$log" >&2
    die "apt-get could not install: $* (full log: $log)"
  fi
}

. /etc/os-release 2>/dev/null || die "cannot read /etc/os-release: unknown platform"

# deps.py needs the system Python; a minimal Debian may not have it yet.
if [ ! -x "$PY" ]; then
  if [ "$MODE" = check ]; then
    say "missing (and needed to read the package.xml files): apt python3"
    exit 1
  fi
  [ "${P2P_SKIP_INSTALL:-0}" = 1 ] && die "$PY is missing (P2P_SKIP_INSTALL=1: install python3 yourself)"
  apt_install python3
fi

PLATFORM="$($PY "$DEPS" platform)" || die "$PY $DEPS platform failed"
say "platform: ${PRETTY_NAME:-?} ($PLATFORM)${P2P_WITH_GUI:+, P2P_WITH_GUI=$P2P_WITH_GUI}"

# "apt NAME" / "pip REQUIREMENT IMPORT" lines of what is missing; sets MISSING_APT/_PIP.
find_missing() {
  local out rc
  set +e
  out="$($PY "$DEPS" --platform "$PLATFORM" missing)"
  rc=$?
  set -e
  [ "$rc" -le 1 ] || die "scripts/deps.py could not resolve the dependencies (above)"
  MISSING_APT=()
  MISSING_PIP=()
  while read -r kind name _; do
    case "$kind" in
      apt) MISSING_APT+=("$name") ;;
      pip) MISSING_PIP+=("$name") ;;
    esac
  done <<< "$out"
}

if [ "$MODE" = check ]; then
  all="$($PY "$DEPS" --platform "$PLATFORM" resolve)" || die "scripts/deps.py failed (above)"
  n_apt=$(grep -c '^apt ' <<< "$all" || true)
  n_pip=$(grep -c '^pip ' <<< "$all" || true)
  find_missing
  n=$(( ${#MISSING_APT[@]} + ${#MISSING_PIP[@]} ))
  if [ "$n" -eq 0 ]; then
    say "--check: nothing missing ($n_apt apt packages, $n_pip pip requirements)"
    exit 0
  fi
  say "--check: $n missing of $n_apt apt packages and $n_pip pip requirements:"
  for p in "${MISSING_APT[@]}"; do printf '  apt %s\n' "$p"; done
  for p in "${MISSING_PIP[@]}"; do printf '  pip %s\n' "$p"; done
  exit 1
fi

if [ "${P2P_SKIP_INSTALL:-0}" != 1 ]; then
  find_missing
  if [ "${#MISSING_APT[@]}" -gt 0 ]; then
    apt_install "${MISSING_APT[@]}"
  else
    say "apt: nothing missing"
  fi
  # PyPI, only the requirements not installed at their pinned version; pip needs --break-system-packages on
  # externally managed Pythons (Debian 12+).
  find_missing
  if [ "${#MISSING_PIP[@]}" -gt 0 ]; then
    [ "$SUDO" = "__nosudo__" ] && die "not root and no sudo: pip install ${MISSING_PIP[*]} yourself"
    PIP_FLAGS=()
    if $PY -m pip install --help 2>/dev/null | grep -q -- --break-system-packages; then
      PIP_FLAGS+=(--break-system-packages)
    fi
    say "pip: installing ${MISSING_PIP[*]}"
    PIP_LOG="$(mktemp -t p2p-pip.XXXXXX.log)"
    if ! $SUDO $PY -m pip install -q --disable-pip-version-check "${PIP_FLAGS[@]}" \
        "${MISSING_PIP[@]}" > "$PIP_LOG" 2>&1; then
      tail -20 "$PIP_LOG" >&2
      die "pip could not install ${MISSING_PIP[*]} (is PyPI reachable? full log: $PIP_LOG)"
    fi
  else
    say "pip: nothing missing"
  fi
  find_missing
  if [ "$(( ${#MISSING_APT[@]} + ${#MISSING_PIP[@]} ))" -gt 0 ]; then
    die "still missing after the install: ${MISSING_APT[*]} ${MISSING_PIP[*]}"
  fi
fi

# Build with the system Python.
if [ "$PLATFORM" = noetic ]; then
  # shellcheck disable=SC1091
  set +u; . /opt/ros/noetic/setup.bash; set -u
fi
command -v catkin_make >/dev/null 2>&1 || die "catkin_make not found: the ROS install is incomplete"
cd "$WS"
say "building $WS"
catkin_make -DPYTHON_EXECUTABLE=$PY -DCATKIN_ENABLE_TESTING=ON -DCMAKE_BUILD_TYPE=Release \
  > "$WS/build.log" 2>&1 || { tail -40 "$WS/build.log" >&2; die "catkin_make failed (full log: $WS/build.log)"; }
touch "$STAMP"
say "built. Use it with: source $WS/devel/setup.bash"
