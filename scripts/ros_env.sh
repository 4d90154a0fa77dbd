# shellcheck shell=bash
# The ROS environment of the p2p_nav scripts: source it (bash), do not run it.
#
#   . scripts/ros_env.sh
#
# 1. PATH with /usr/bin first: ROS lives in the system Python, no other python3 may
#    shadow it.
# 2. Sources catkin_ws/devel/setup.bash (every package on the ROS path).
# 3. Loopback by default: the sim, the tests and the tools run on one machine, so unless
#    you set ROS_IP, ROS_HOSTNAME or ROS_MASTER_URI yourself, ROS talks over 127.0.0.1
#    (ROS_IP=127.0.0.1, ROS_MASTER_URI=http://127.0.0.1:11311). Every node then works on
#    a machine whose hostname does not resolve, and the master and the nodes listen on
#    loopback only. When you set any of the three, nothing is changed: for the real robot
#    and a laptop, set ROS_MASTER_URI=http://<robot>:11311 and ROS_IP=<this machine's
#    address> (or ROS_HOSTNAME) before calling a script.
# 4. One BLAS thread for numpy (OPENBLAS_NUM_THREADS, OMP_NUM_THREADS, MKL_NUM_THREADS = 1
#    unless you set them): OpenBLAS otherwise spins a thread per core between the small
#    matrix operations (p2p_nav_core.blas; the node runner sets the same for every node).
# Your own values are read before devel/setup.bash runs: its roslaunch hook sets
# ROS_MASTER_URI=http://localhost:11311 when it is unset, which is not a choice of yours.
_p2p_repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PATH="/usr/bin:/bin:/usr/sbin:/sbin:$PATH"
if [ -n "${ROS_IP:-}" ] || [ -n "${ROS_HOSTNAME:-}" ] || [ -n "${ROS_MASTER_URI:-}" ]; then
  _p2p_user_network=1
else
  _p2p_user_network=0
fi
case "$-" in *u*) _p2p_nounset=1; set +u ;; *) _p2p_nounset=0 ;; esac
# shellcheck disable=SC1091
. "$_p2p_repo/catkin_ws/devel/setup.bash"
[ "$_p2p_nounset" = 1 ] && set -u
if [ "$_p2p_user_network" = 0 ]; then
  export ROS_IP=127.0.0.1
  export ROS_MASTER_URI=http://127.0.0.1:11311
fi
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
export MKL_NUM_THREADS="${MKL_NUM_THREADS:-1}"
unset _p2p_repo _p2p_user_network _p2p_nounset
