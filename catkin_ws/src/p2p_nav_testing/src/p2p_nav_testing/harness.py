"""The rostest harness of the node tests that own the ROS clock.

A node test subclasses :class:`ClockedNodeTest` and names its test node, the node under test
and the private parameters it reads. ``setUpClass`` then inits the test node, reads the
parameters into ``cls.p`` and starts a :class:`~p2p_nav_testing.sim_clock.SimClock` on
``/clock`` (``/use_sim_time`` must be true in the .test file) at ``~clock_rate`` of real time
when that parameter is listed, else at :attr:`ClockedNodeTest.CLOCK_RATE`. Stop latencies
recorded with :meth:`ClockedNodeTest.record_latencies` are reported at the end, one
``[timing]`` line per path on stderr and in the log, so a CI log shows worst, median and
best of every timed path.

Why the test owns the clock: its bounds are then the node's rule in ROS time, and a loaded
machine cannot fail them (run at a quarter of real time, a delay of the machine counts a
quarter against the bound; held, a timeout is exact).
"""
import statistics
import sys
import time
import unittest

import rospy
from rosgraph_msgs.msg import Clock

from p2p_nav_testing.sim_clock import SimClock

#: ROS time at which a test's clock starts (s): far from 0, so that no stamp is "unset".
CLOCK_START_S = 1000.0
POLL_S = 0.005


def start_test_clock(rate=1.0, start_s=CLOCK_START_S):
    """A started SimClock that publishes ``/clock`` (a rospy node must be initialised)."""
    pub = rospy.Publisher('/clock', Clock, queue_size=10)
    return SimClock(start_s, rate=rate, publish_ns=lambda ns: pub.publish(
        Clock(clock=rospy.Time(nsecs=ns)))).start()


def timing_line(subject, path, latencies_s):
    """``[timing] <subject> <path>: worst .. s, median .. s, best .. s over N``."""
    lat = list(latencies_s)
    return (f'[timing] {subject} {path}: worst {max(lat):.4f} s, median '
            f'{statistics.median(lat):.4f} s, best {min(lat):.4f} s over {len(lat)}')


class ClockedNodeTest(unittest.TestCase):
    """Base class of a node rostest on a test-owned ROS clock (see the module docstring)."""

    TEST_NODE = 'rt_node'       # name of the test's own node
    SUBJECT = 'node'            # the node under test, in the timing report
    PARAMS = ()                 # private parameters of the test node, read into cls.p
    CLOCK_RATE = 1.0            # clock rate when ~clock_rate is not among PARAMS
    WAIT_S = 10.0               # wall-time limit of wait_for when ~wait_s is not in PARAMS

    @classmethod
    def setUpClass(cls):
        rospy.init_node(cls.TEST_NODE)
        cls.p = {k: rospy.get_param('~' + k) for k in cls.PARAMS}
        cls.clock = start_test_clock(float(cls.p.get('clock_rate', cls.CLOCK_RATE)))
        cls.results = {}

    @classmethod
    def tearDownClass(cls):
        for path, latencies in cls.results.items():
            line = timing_line(cls.SUBJECT, path, latencies)
            print(line, file=sys.stderr)
            rospy.loginfo(line)

    def record_latencies(self, path, latencies_s):
        """Keep the stop latencies (s) of a timed path for the report."""
        type(self).results[path] = list(latencies_s)

    def wait_for(self, cond, what, wait_s=None):
        """Poll ``cond()`` until true, or fail naming ``what`` (a string or a callable giving
        one) after ``wait_s`` (default ``~wait_s``) of wall time."""
        limit_s = wait_s or self.p.get('wait_s', self.WAIT_S)
        deadline = time.monotonic() + limit_s
        while time.monotonic() < deadline and not rospy.is_shutdown():
            if cond():
                return
            time.sleep(POLL_S)
        self.fail(f'timed out waiting for {what() if callable(what) else what}')
