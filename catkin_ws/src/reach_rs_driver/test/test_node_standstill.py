"""reach_rs_driver's node (handle_line) on receivers standing still, without a master.

Real u-blox ZED-F9P/F9R lines with an empty course and a speed of a few hundredths of a
knot must give a zero ``vel`` and no warning; an empty course at 2 knots is still a
rejected line with a warning. rospy is imported (messages, rospy.Time) but no master is
contacted: the runtime's parameters (the code defaults), publishers, the link reader and
the log calls are replaced.
"""
import types

import pytest
import rospy

from p2p_nav_core.nmea import write as nmea
from p2p_nav_runtime.params import Params
from reach_rs_driver import node as driver_node

STANDSTILL_RMC_41 = '$GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,0.011,,200420,,,R,V*01'
STANDSTILL_VTG = '$GNVTG,,T,,M,0.025,N,0.045,K,A*3B'
GGA_FIX = nmea.format_gga(1587374742.0, 48.773347777, 8.912081827).strip()


class FakePub:
    def __init__(self, topic, msg_type, queue_size=None):
        self.topic, self.msgs = topic, []

    def publish(self, msg):
        self.msgs.append(msg)


class FakeReader:
    def __init__(self, transport, on_lines, on_event, reconnect_max_backoff_s=None):
        self.connections = self.bytes_received = 0
        self.assembler = types.SimpleNamespace(overflows=0)

    def start(self):
        pass

    def stop(self):
        pass


@pytest.fixture
def driver(monkeypatch):
    logs = []
    monkeypatch.setattr(driver_node.rospy, 'get_param', lambda name, default=None: default)
    monkeypatch.setattr(driver_node.rospy, 'Publisher', FakePub)
    monkeypatch.setattr(driver_node.rospy, 'on_shutdown', lambda f: None)
    monkeypatch.setattr(driver_node, 'LinkReader', FakeReader)
    monkeypatch.setattr(driver_node.diagnostics, 'start', lambda *args, **kwargs: None)
    for level in ('loginfo', 'logwarn', 'logerr'):
        monkeypatch.setattr(driver_node.rospy, level,
                            lambda *a, _l=level: logs.append((_l, a[0] % a[1:] if a[1:] else a[0])))
        monkeypatch.setattr(driver_node.rospy, level + '_throttle',
                            lambda period, text, _l=level: logs.append((_l, text)))
    runtime = types.SimpleNamespace(params=Params(lambda name, default: default),
                                    timer=lambda *args, **kwargs: None)
    d = driver_node.ReachRsDriver(runtime)
    d.logs = logs
    return d


def warnings(d):
    return [text for level, text in d.logs if level in ('logwarn', 'logerr')]


def test_standstill_rmc_publishes_zero_vel_without_warning(driver):
    driver.handle_line(GGA_FIX, rospy.Time(100.0))
    driver.handle_line(STANDSTILL_RMC_41, rospy.Time(100.05))
    vels = driver.vel_pub.msgs
    assert len(vels) == 1
    assert (vels[0].twist.linear.x, vels[0].twist.linear.y) == (0.0, 0.0)
    assert vels[0].header.stamp == rospy.Time(100.05)
    assert warnings(driver) == []
    assert driver.counts['standstill'] == 1 and driver.counts['rejected'] == 0
    assert '1 velocities (1 standing still)' in driver.stats_text()


def test_standstill_vtg_fallback_publishes_zero_vel_without_warning(driver):
    # a stream without RMC: VTG gives vel while the last GGA had a fix
    driver.handle_line(GGA_FIX, rospy.Time(100.0))
    driver.handle_line(STANDSTILL_VTG, rospy.Time(100.05))
    driver.handle_line(nmea.with_checksum('GNVTG,,T,,M,,N,0.045,K,A').strip(),
                       rospy.Time(100.15))
    assert [(m.twist.linear.x, m.twist.linear.y) for m in driver.vel_pub.msgs] == \
        [(0.0, 0.0), (0.0, 0.0)]
    assert warnings(driver) == []


def test_empty_course_at_two_knots_is_rejected_and_warned(driver):
    driver.handle_line(GGA_FIX, rospy.Time(100.0))
    driver.handle_line(nmea.with_checksum(
        'GNRMC,092542.00,A,4846.4008666,N,00854.7249096,E,2.000,,200420,,,R,V').strip(),
        rospy.Time(100.05))
    assert driver.vel_pub.msgs == []
    assert driver.counts['rejected'] == 1
    w = warnings(driver)
    assert len(w) == 1 and 'empty course with non-zero speed' in w[0], w
