#!/usr/bin/env bash
# Install what the p2p_nav workspace needs and build it. Idempotent: a second run installs
# nothing and catkin_make rebuilds only what changed.
#
#   Debian 12/13 : ROS 1 from Debian's own packages (ROS_DISTRO=Debian), system Python.
#   Ubuntu 20.04 : ROS Noetic from /opt/ros/noetic.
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

say() { printf '[setup] %s\n' "$*"; }
die() { printf '[setup] ERROR: %s\n' "$*" >&2; exit 1; }

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null 2>&1; then SUDO="sudo"; else SUDO="__nosudo__"; fi
fi

. /etc/os-release 2>/dev/null || die "cannot read /etc/os-release: unknown platform"

# Debian's package names (Debian 12 "bookworm" and 13 "trixie" carry the same ones).
DEBIAN_PKGS=(
  catkin catkin-lint python3-catkin-pkg librostest-dev rosbash
  python3-rospy python3-rostest python3-roslaunch python3-rosmaster python3-rosparam
  python3-rosservice python3-rostopic python3-rosmsg python3-rosnode python3-rosbag
  ros-message-generation ros-message-runtime python3-genpy python3-empy
  ros-std-msgs python3-std-msgs ros-sensor-msgs python3-sensor-msgs
  ros-geometry-msgs python3-geometry-msgs ros-nav-msgs python3-nav-msgs
  python3-rosgraph-msgs ros-tf2-msgs python3-tf2-msgs python3-tf2-ros
  python3-pyproj python3-numpy python3-scipy python3-yaml python3-serial
  python3-pytest python3-hypothesis python3-matplotlib python3-pip
  cmake g++ make
)
GUI_PKGS=(rviz xvfb x11-apps imagemagick)
# Ubuntu 20.04 + Noetic: the same pieces under their ros-noetic-* / Ubuntu names.
NOETIC_PKGS=(
  ros-noetic-ros-base ros-noetic-rostest ros-noetic-roslaunch ros-noetic-rosbag
  ros-noetic-message-generation ros-noetic-message-runtime
  ros-noetic-std-msgs ros-noetic-sensor-msgs ros-noetic-geometry-msgs ros-noetic-nav-msgs
  ros-noetic-tf2-ros python3-catkin-lint python3-pyproj python3-numpy python3-scipy
  python3-yaml python3-serial python3-pytest python3-hypothesis python3-matplotlib python3-pip
  cmake g++ make
)
NOETIC_GUI_PKGS=(ros-noetic-rviz xvfb x11-apps imagemagick)
# From PyPI where the distribution has no package.
PIP_REQS="$REPO/scripts/requirements-pip.txt"

ROS_SETUP=""
if [ -f /opt/ros/noetic/setup.bash ] || { [ "${ID:-}" = ubuntu ] && [ "${VERSION_ID:-}" = 20.04 ]; }; then
  PLATFORM=noetic
  PKGS=("${NOETIC_PKGS[@]}")
  GUI=("${NOETIC_GUI_PKGS[@]}")
  ROS_SETUP=/opt/ros/noetic/setup.bash
elif [ "${ID:-}" = debian ] || [[ " ${ID_LIKE:-} " == *" debian "* ]]; then
  PLATFORM=debian
  PKGS=("${DEBIAN_PKGS[@]}")
  GUI=("${GUI_PKGS[@]}")
else
  die "unsupported platform ${PRETTY_NAME:-unknown}: use Debian 12/13 or Ubuntu 20.04 with ROS Noetic"
fi
if [ "${P2P_WITH_GUI:-1}" != 0 ]; then PKGS+=("${GUI[@]}"); fi
say "platform: ${PRETTY_NAME:-?} ($PLATFORM)"

missing_debs() {
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || printf '%s\n' "$p"
  done
}

if [ "${P2P_SKIP_INSTALL:-0}" != 1 ]; then
  mapfile -t MISSING < <(missing_debs "${PKGS[@]}")
  if [ "${#MISSING[@]}" -gt 0 ]; then
    [ "$SUDO" = "__nosudo__" ] && die "not root and no sudo: install these yourself: ${MISSING[*]}"
    say "installing ${#MISSING[@]} packages with apt: ${MISSING[*]}"
    $SUDO apt-get update -qq || die "apt-get update failed (network or sources.list?)"
    APT_LOG="$(mktemp -t p2p-apt.XXXXXX.log)"
    if ! DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends \
        "${MISSING[@]}" > "$APT_LOG" 2>&1; then
      tail -20 "$APT_LOG" >&2
      die "apt-get could not install: ${MISSING[*]} (full log: $APT_LOG)"
    fi
  else
    say "apt: all ${#PKGS[@]} packages already installed"
  fi

  # PyPI packages, only those whose import fails; pip needs --break-system-packages on
  # externally managed Pythons (Debian 12+).
  PIP_FLAGS=()
  if $PY -m pip install --help 2>/dev/null | grep -q -- --break-system-packages; then
    PIP_FLAGS+=(--break-system-packages)
  fi
  while IFS='|' read -r req module; do
    [ -z "$req" ] && continue
    if ! $PY -c "import $module" >/dev/null 2>&1; then
      say "pip: installing $req"
      [ "$SUDO" = "__nosudo__" ] && die "not root and no sudo: pip install $req yourself"
      PIP_LOG="$(mktemp -t p2p-pip.XXXXXX.log)"
      if ! $SUDO $PY -m pip install -q --disable-pip-version-check "${PIP_FLAGS[@]}" "$req" > "$PIP_LOG" 2>&1; then
        tail -20 "$PIP_LOG" >&2
        die "pip could not install $req (is PyPI reachable? full log: $PIP_LOG)"
      fi
    fi
  done < <(sed -e 's/#.*//' -e '/^\s*$/d' "$PIP_REQS" | awk '{print $1 "|" $2}')
fi

# Build with the system Python.
if [ -n "$ROS_SETUP" ]; then
  # shellcheck disable=SC1090
  set +u; . "$ROS_SETUP"; set -u
fi
command -v catkin_make >/dev/null 2>&1 || die "catkin_make not found: the ROS install is incomplete"
cd "$WS"
say "building $WS"
catkin_make -DPYTHON_EXECUTABLE=$PY -DCATKIN_ENABLE_TESTING=ON -DCMAKE_BUILD_TYPE=Release \
  > "$WS/build.log" 2>&1 || { tail -40 "$WS/build.log" >&2; die "catkin_make failed (full log: $WS/build.log)"; }
say "built. Use it with: source $WS/devel/setup.bash"
