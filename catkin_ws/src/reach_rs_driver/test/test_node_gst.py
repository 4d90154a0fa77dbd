"""reach_rs_driver's node (handle_line) with GGA + GST, without a master.

gnss_status carries each GGA's quality, fix type, satellites, HDOP and age of corrections
with the header of its fix; a GST gives the next fix of the same quality its sigmas as a
DIAGONAL_KNOWN covariance; a GST with a bad checksum is a rejected line. As in
test_node_standstill.py, rospy is imported but no master is contacted.
"""
import math
import types

import pytest
import rospy
from sensor_msgs.msg import NavSatFix, NavSatStatus

from p2p_nav_core.nmea import write as nmea
from p2p_nav_runtime.params import Params
from reach_rs_driver import node as driver_node
from reach_rs_driver.msg import GnssStatus

T0 = 1534241730.2      # 2018-08-14 10:15:30.20 UTC
LAT, LON = 50.98244959, 3.77793531


class FakePub:
    def __init__(self, topic, msg_type, queue_size=None):
        self.topic, self.msg_type, self.msgs = topic, msg_type, []

    def publish(self, msg):
        assert isinstance(msg, self.msg_type)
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
    monkeypatch.setattr(driver_node.rospy, 'Publisher', FakePub)
    monkeypatch.setattr(driver_node, 'LinkReader', FakeReader)
    monkeypatch.setattr(driver_node.diagnostics, 'start', lambda *args, **kwargs: None)
    for level in ('loginfo', 'logwarn', 'logerr'):
        monkeypatch.setattr(driver_node.rospy, level, lambda *a: None)
        monkeypatch.setattr(driver_node.rospy, level + '_throttle', lambda *a: None)
    runtime = types.SimpleNamespace(params=Params(lambda name, default: default),
                                    timer=lambda *args, **kwargs: None)
    return driver_node.ReachRsDriver(runtime)


def epoch(d, k, quality, gst_sigmas=None, receipt_s=100.0):
    """GGA (+ GST) of epoch k (0.2 s apart) received at ROS time receipt_s + 0.2 k."""
    t = T0 + 0.2 * k
    stamp = rospy.Time(receipt_s + 0.2 * k)
    d.handle_line(nmea.format_gga(t, LAT, LON, quality=quality, num_sats=20 - k,
                                  hdop=0.5 + 0.1 * k, age_s=1.0 + k).strip(), stamp)
    if gst_sigmas is not None:
        d.handle_line(nmea.format_gst(t, *gst_sigmas).strip(), stamp)


def test_gnss_status_beside_every_fix(driver):
    epoch(driver, 0, 4)
    epoch(driver, 1, 5)
    epoch(driver, 2, 0)
    fixes, status = driver.fix_pub.msgs, driver.status_pub.msgs
    assert driver.status_pub.topic == 'gnss_status'
    assert [f.status.status for f in fixes] == [NavSatStatus.STATUS_GBAS_FIX] * 2 + [
        NavSatStatus.STATUS_NO_FIX]
    assert [(s.quality, s.fix_type) for s in status] == [
        (4, GnssStatus.FIX_RTK_FIXED), (5, GnssStatus.FIX_RTK_FLOAT), (0, GnssStatus.FIX_NONE)]
    assert [s.header for s in status] == [f.header for f in fixes]
    assert status[1].header.stamp == rospy.Time(100.2) and status[1].header.frame_id == 'gps'
    assert [s.satellites for s in status[:2]] == [20, 19]
    assert [s.hdop for s in status[:2]] == pytest.approx([0.5, 0.6])
    assert [s.age_of_corrections_s for s in status[:2]] == pytest.approx([1.0, 2.0])
    assert math.isnan(status[2].age_of_corrections_s)      # no fix: no age written


def test_gst_covariance_after_the_first_epoch(driver):
    epoch(driver, 0, 4, (0.012, 0.010, 0.024))
    epoch(driver, 1, 4, (0.013, 0.011, 0.026))
    epoch(driver, 2, 5, (0.40, 0.35, 0.80))      # fixed -> float: HDOP once
    epoch(driver, 3, 5)
    types_ = [f.position_covariance_type for f in driver.fix_pub.msgs]
    assert types_ == [NavSatFix.COVARIANCE_TYPE_APPROXIMATED,
                      NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN,
                      NavSatFix.COVARIANCE_TYPE_APPROXIMATED,
                      NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN]
    # epoch 1 gets epoch 0's sigmas: east = lon 0.010, north = lat 0.012, up 0.024
    c = driver.fix_pub.msgs[1].position_covariance
    assert (c[0], c[4], c[8]) == pytest.approx((1.0e-4, 1.44e-4, 5.76e-4))
    c = driver.fix_pub.msgs[3].position_covariance
    assert (c[0], c[4], c[8]) == pytest.approx((0.1225, 0.16, 0.64))
    # epoch 2: quality 5, HDOP 0.7: (0.7 * 4)^2 = 7.84 (epe_quality5 4 m)
    assert driver.fix_pub.msgs[2].position_covariance[0] == pytest.approx(7.84)
    assert driver.counts['gst'] == 3 and driver.counts['gst_covariance'] == 2
    assert '4 fixes (2 with the covariance of a GST)' in driver.stats_text()


def test_gst_with_a_bad_checksum_is_rejected(driver):
    line = nmea.format_gst(T0, 0.012, 0.010, 0.024).strip()
    bad = line[:-2] + '%02X' % (int(line[-2:], 16) ^ 0x10)
    epoch(driver, 0, 4)
    driver.handle_line(bad, rospy.Time(100.0))
    epoch(driver, 1, 4)
    assert driver.counts['rejected'] == 1 and driver.counts['gst'] == 0
    assert driver.fix_pub.msgs[1].position_covariance_type == \
        NavSatFix.COVARIANCE_TYPE_APPROXIMATED
