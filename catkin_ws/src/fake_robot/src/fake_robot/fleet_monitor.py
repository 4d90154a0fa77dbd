"""fleet_monitor: waits for every robot's sim summary, prints the fleet table, ends the run.

launch/fleet.launch starts it with ``~n`` robots; it subscribes each robot's latched
``/robotK/sim_summary`` (sim_monitor's summary, YAML), and when all n have come (or
``~wall_timeout_s`` of wall time passed, 0 = never) it prints the fleet table (per robot:
finished, time, max and RMS cross-track error; how many finished; the real-time factor
achieved), publishes it latched on ``fleet_summary`` (std_msgs/String, YAML), writes it to
``~summary_file`` (YAML) when set, and with ``~shutdown_on_end`` (true) ends the launch as
sim_monitor does (SIGINT to roslaunch).

The real-time factor is sim time over wall time from the moment the clock starts moving
(every robot's monitor connected) to the last summary: what the fleet achieved against
``~speedup``, the pace asked for. It is measured here, in wall time, by :meth:`run`'s own
loop: a sim-time timer would stand still with the clock it measures.
"""
import threading
import time

import rospy
import yaml
from std_msgs.msg import String

from p2p_nav_core.sim.fleet import format_fleet, fleet_summary, robot_names, summary_row

from fake_robot.monitor import end_roslaunch, write_summary

POLL_S = 0.05        # wall time between two looks at the clock and the summaries


class FleetMonitor:
    """Collects the robots' summaries, measures the real-time factor, reports the fleet."""

    def __init__(self, runtime):
        params = runtime.params
        self.names = robot_names(params.integer('n', 1, lo=1))
        self.speedup = params.number('speedup', 1.0, positive=True)
        self.wall_timeout_s = params.number('wall_timeout_s', 0.0, nonnegative=True)
        self.summary_file = params.string('summary_file', '', allow_empty=True)
        self.shutdown_on_end = params.boolean('shutdown_on_end', True)
        self._lock = threading.Lock()
        self._summaries = {}
        self._subs = [rospy.Subscriber(f'/{name}/sim_summary', String, self._on_summary,
                                       callback_args=name, queue_size=1)
                      for name in self.names]
        self.pub = rospy.Publisher('fleet_summary', String, queue_size=1, latch=True)
        rospy.loginfo('fleet_monitor: waiting for the summaries of %s', ', '.join(self.names))

    def _on_summary(self, msg, name):
        try:
            s = yaml.safe_load(msg.data)
        except yaml.YAMLError as e:
            rospy.logerr('fleet_monitor: unreadable summary of %s: %s', name, e)
            return
        with self._lock:
            first = name not in self._summaries
            self._summaries[name] = s if isinstance(s, dict) else None
        if first:
            rospy.loginfo('fleet_monitor: %s ended (%s)', name,
                          s.get('reason') if isinstance(s, dict) else 'no summary')

    def run(self):
        """Wall-time loop: note when the clock starts, wait for every summary, report."""
        start_wall = start_sim = None
        begun = time.monotonic()
        first_sim = None
        while not rospy.is_shutdown():
            now_sim = rospy.get_rostime().to_sec()
            now_wall = time.monotonic()
            if now_sim > 0 and first_sim is None:
                first_sim = now_sim
            if start_wall is None and first_sim is not None and now_sim > first_sim:
                start_wall, start_sim = now_wall, now_sim
            with self._lock:
                done = len(self._summaries) == len(self.names)
            timed_out = (self.wall_timeout_s > 0
                         and now_wall - begun > self.wall_timeout_s)
            if done or timed_out:
                if timed_out and not done:
                    rospy.logwarn('fleet_monitor: ~wall_timeout_s %.0f s passed without '
                                  'every summary', self.wall_timeout_s)
                self._report(None if start_wall is None else now_sim - start_sim,
                             None if start_wall is None else now_wall - start_wall)
                break
            time.sleep(POLL_S)
        if self.shutdown_on_end and not rospy.is_shutdown():
            if not end_roslaunch():
                rospy.signal_shutdown('fleet run ended')
        while not rospy.is_shutdown():      # not rospy.spin(): it looks every 0.5 s
            time.sleep(POLL_S)

    def _report(self, sim_s, wall_s):
        with self._lock:
            rows = [summary_row(n, self._summaries.get(n)) for n in self.names]
        s = fleet_summary(rows, sim_s, wall_s, self.speedup)
        for line in format_fleet(s):
            print(line, flush=True)
        text = yaml.safe_dump(s, sort_keys=False, default_flow_style=False)
        self.pub.publish(String(data=text))
        if self.summary_file:
            write_summary(self.summary_file, s, text, 'fleet_monitor')
