"""MotorDriver with fake SPI/GPIO: exact bytes, CS framing and pin levels (pytest, no ROS)."""
import pytest

from motor_driver.driver import CS_ROLE, MotorDriver, initial_levels, is_safe_output
from motor_driver.hardware import DryRunPins, DryRunSpi, HardwareError, SpidevPort

HIGH, LOW = 1, 0
LEFT_DIR = ('dir_front_left', 'dir_rear_left')
RIGHT_DIR = ('dir_front_right', 'dir_rear_right')
LEFT_STOP = ('stop_front_left', 'stop_rear_left')
RIGHT_STOP = ('stop_front_right', 'stop_rear_right')
STOPS = LEFT_STOP + RIGHT_STOP


class Bus:
    """One log of everything written, so SPI bytes and CS edges can be checked in order."""

    def __init__(self):
        self.events = []
        self.levels = {}
        self.spi_closed = False

    def frames(self):
        return [e[1] for e in self.events if e[0] == 'spi']

    def clear(self):
        self.events = []


class FakeSpi:
    def __init__(self, bus):
        self.bus = bus

    def transfer(self, data):
        # The DAC latches a frame only while CS is low.
        assert self.bus.levels.get(CS_ROLE) == LOW, 'SPI transfer with CS high'
        self.bus.events.append(('spi', list(data)))

    def close(self):
        self.bus.spi_closed = True


class FakePins:
    def __init__(self, bus):
        self.bus = bus

    def write(self, role, level):
        self.bus.levels[role] = level
        self.bus.events.append(('pin', role, level))

    def close(self):
        pass


@pytest.fixture
def rig():
    bus = Bus()
    drv = MotorDriver(FakeSpi(bus), FakePins(bus), timeout_s=0.5, period_s=0.02)
    return bus, drv


def levels(bus, roles):
    return {bus.levels[r] for r in roles}


def test_start_state(rig):
    bus, drv = rig
    drv.start()
    # wake 0xD000, then load A 0 (0x9000) and load B 0 (0xA000)
    assert bus.frames() == [[0xD0, 0x00], [0x90, 0x00], [0xA0, 0x00]]
    assert levels(bus, STOPS) == {HIGH}
    assert bus.levels['enable'] == HIGH
    assert bus.levels[CS_ROLE] == HIGH
    assert drv.is_safe


def test_each_frame_is_framed_by_cs(rig):
    bus, drv = rig
    drv.start()
    bus.clear()
    drv.command(139, 300, stamp_s=10.0)
    cs = [(i, e[2]) for i, e in enumerate(bus.events) if e[0] == 'pin' and e[1] == CS_ROLE]
    spi = [i for i, e in enumerate(bus.events) if e[0] == 'spi']
    assert len(spi) == 2 and len(cs) == 4
    for k, i in enumerate(spi):
        (lo_i, lo), (hi_i, hi) = cs[2 * k], cs[2 * k + 1]
        assert (lo, hi) == (LOW, HIGH) and lo_i < i < hi_i


def test_forward_command(rig):
    bus, drv = rig
    drv.start()
    bus.clear()
    drv.command(139, 300, stamp_s=10.0)
    # 139 << 2 = 0x22C -> 0x922C; 300 << 2 = 0x4B0 -> 0xA4B0
    assert bus.frames() == [[0x92, 0x2C], [0xA4, 0xB0]]
    assert levels(bus, LEFT_DIR) == {HIGH}       # left forward = HIGH
    assert levels(bus, RIGHT_DIR) == {LOW}       # right forward = LOW
    assert levels(bus, STOPS) == {LOW}
    # stop pins are released only after both frames
    last_spi = max(i for i, e in enumerate(bus.events) if e[0] == 'spi')
    releases = [i for i, e in enumerate(bus.events) if e[0] == 'pin' and e[1] in STOPS]
    assert min(releases) > last_spi
    assert not drv.is_safe


def test_reverse_command(rig):
    bus, drv = rig
    drv.start()
    bus.clear()
    drv.command(-100, -250, stamp_s=1.0)
    # |-100| << 2 = 0x190 -> 0x9190; |-250| << 2 = 0x3E8 -> 0xA3E8
    assert bus.frames() == [[0x91, 0x90], [0xA3, 0xE8]]
    assert levels(bus, LEFT_DIR) == {LOW}
    assert levels(bus, RIGHT_DIR) == {HIGH}
    assert levels(bus, STOPS) == {LOW}


def test_one_side_zero_stops_that_side_first(rig):
    bus, drv = rig
    drv.start()
    drv.command(200, 200, stamp_s=1.0)
    bus.clear()
    drv.command(0, 200, stamp_s=1.1)
    assert bus.frames() == [[0x90, 0x00], [0xA3, 0x20]]   # 200 << 2 = 0x320
    assert levels(bus, LEFT_STOP) == {HIGH}
    assert levels(bus, RIGHT_STOP) == {LOW}
    first_spi = min(i for i, e in enumerate(bus.events) if e[0] == 'spi')
    asserts = [i for i, e in enumerate(bus.events) if e[0] == 'pin' and e[1] in LEFT_STOP]
    assert max(asserts) < first_spi                      # stopped before the speed changes


def test_timeout_gives_zero_and_stop(rig):
    bus, drv = rig
    drv.start()
    drv.command(150, 150, stamp_s=100.0)
    # stale when age + period (0.02 s) > timeout (0.5 s), i.e. age > 0.48 s
    assert drv.tick(100.4) is False                      # 0.42 <= 0.5
    assert drv.tick(100.47) is False                     # 0.49 <= 0.5: next tick is at 0.49
    assert levels(bus, STOPS) == {LOW}
    bus.clear()
    assert drv.tick(100.49) is True                      # 0.51 > 0.5 (the old rule: 0.49
    assert bus.frames() == [[0x90, 0x00], [0xA0, 0x00]]  # <= 0.5 kept driving until 0.51)
    assert levels(bus, STOPS) == {HIGH}
    bus.clear()
    assert drv.tick(100.7) is True                       # written once, not every tick
    assert bus.frames() == []
    drv.command(150, 150, stamp_s=101.0)                 # a new command resumes
    assert levels(bus, STOPS) == {LOW}


def test_no_command_ever_is_stale_and_time_jump_back_is_safe(rig):
    bus, drv = rig
    drv.start()
    assert drv.tick(0.0) is True
    drv.command(150, 150, stamp_s=50.0)
    assert drv.tick(10.0) is True                        # ROS time went backwards
    assert levels(bus, STOPS) == {HIGH}


def test_shutdown_is_safe_and_final(rig):
    bus, drv = rig
    drv.start()
    drv.command(250, -250, stamp_s=5.0)
    bus.clear()
    drv.shutdown()
    assert bus.frames() == [[0x90, 0x00], [0xA0, 0x00]]
    assert levels(bus, STOPS) == {HIGH}
    assert bus.spi_closed
    bus.clear()
    drv.command(250, 250, stamp_s=5.1)                   # ignored after shutdown
    drv.stop()
    drv.shutdown()
    assert bus.events == []


def test_initial_levels_are_safe():
    lv = initial_levels()
    assert lv[CS_ROLE] == HIGH and lv['enable'] == HIGH
    assert {lv[r] for r in STOPS} == {HIGH}


def test_dry_run_reports_frames_and_pin_changes():
    lines = []
    pins = {r: i for i, r in enumerate(initial_levels())}
    drv = MotorDriver(DryRunSpi(lines.append), DryRunPins(pins, lines.append), timeout_s=0.5,
                      period_s=0.02)
    drv.start()
    drv.command(139, 0, stamp_s=1.0)
    assert 'SPI 0x92 0x2C' in lines
    assert 'SPI 0xA0 0x00' in lines
    assert f'GPIO BCM {pins["stop_front_left"]} (stop_front_left) -> LOW' in lines


def test_missing_spi_device_names_it():
    with pytest.raises(HardwareError, match=r'/dev/spidev7\.3'):
        SpidevPort(7, 3, 1_000_000)


def test_bad_timeout_refused():
    bus = Bus()
    with pytest.raises(ValueError, match='timeout_s'):
        MotorDriver(FakeSpi(bus), FakePins(bus), timeout_s=0.0, period_s=0.0)
    # a watchdog period as long as the timeout could never drive
    with pytest.raises(ValueError, match=r'period \(0\.5 s\).*timeout_s \(0\.5 s\)'):
        MotorDriver(FakeSpi(bus), FakePins(bus), timeout_s=0.5, period_s=0.5)


def test_every_write_is_reported_once():
    bus = Bus()
    seen = []
    drv = MotorDriver(FakeSpi(bus), FakePins(bus), timeout_s=0.5, period_s=0.02,
                      on_output=seen.append)
    drv.start()                                          # 1: safe
    drv.command(100, 120, stamp_s=1.0)                   # 2: 100 / 120, running
    assert drv.tick(1.2) is False                        # nothing written
    drv.stop()                                           # 3: safe
    drv.command(100, 120, stamp_s=2.0)                   # 4
    assert drv.tick(2.49) is True                        # 5: watchdog (0.49 + 0.02 > 0.5)
    assert drv.tick(2.6) is True                         # already safe: nothing written
    drv.shutdown()                                       # 6: safe
    drv.command(100, 120, stamp_s=3.0)                   # closed: nothing
    assert [(o.dac_a, o.dac_b, is_safe_output(o)) for o in seen] == [
        (0, 0, True), (100, 120, False), (0, 0, True), (100, 120, False), (0, 0, True),
        (0, 0, True)]
    assert seen[1].pins['stop_front_left'] == LOW and seen[0].pins['stop_front_left'] == HIGH


def test_is_safe_output():
    from p2p_nav_core.hw.ltc1661 import MotorOutput, safe_output, wheel_output
    assert is_safe_output(safe_output())
    assert is_safe_output(wheel_output(0, 0))
    assert not is_safe_output(wheel_output(0, 1))          # right side runs
    pins = dict(safe_output().pins, stop_rear_right=LOW)    # codes 0, one stop line released
    assert not is_safe_output(MotorOutput(0, 0, pins))


def test_out_of_range_commands_are_clamped_and_sign_is_direction(rig):
    # the driver knows no dac_max (drive_controller's parameter): |value| is clamped to the
    # DAC's full scale 1023 and a negative value reverses that side
    bus, drv = rig
    drv.start()
    bus.clear()
    drv.command(2000, -50, stamp_s=1.0)
    # 1023 << 2 = 0xFFC -> 0x9FFC; 50 << 2 = 0xC8 -> 0xA0C8
    assert bus.frames() == [[0x9F, 0xFC], [0xA0, 0xC8]]
    assert (drv.output.dac_a, drv.output.dac_b) == (1023, 50)
    assert levels(bus, LEFT_DIR) == {HIGH}                # left forward
    assert levels(bus, RIGHT_DIR) == {HIGH}               # right reversed (forward is LOW)
    assert levels(bus, STOPS) == {LOW}
    bus.clear()
    drv.command(-32768, 32767, stamp_s=1.1)               # int16 extremes
    assert bus.frames() == [[0x9F, 0xFC], [0xAF, 0xFC]]
    assert levels(bus, LEFT_DIR) == {LOW}
    assert levels(bus, RIGHT_DIR) == {LOW}


def test_gpiozero_pins_with_mock_factory():
    from gpiozero import Device
    from gpiozero.pins.mock import MockFactory
    old = Device.pin_factory
    Device.pin_factory = MockFactory()
    try:
        from motor_driver.hardware import GpiozeroPins
        pin_of_role = {CS_ROLE: 26, 'enable': 4, 'stop_front_left': 17, 'dir_front_left': 23}
        lv = initial_levels()
        pins = GpiozeroPins(pin_of_role, {r: lv[r] for r in pin_of_role})
        state = {r: Device.pin_factory.pin(p).state for r, p in pin_of_role.items()}
        assert state == {CS_ROLE: 1, 'enable': 1, 'stop_front_left': 1, 'dir_front_left': 1}
        pins.write('stop_front_left', LOW)
        assert Device.pin_factory.pin(17).state == 0
        pins.close()
    finally:
        Device.pin_factory.reset()
        Device.pin_factory = old


def test_spidev_port_mode_speed_and_bytes(monkeypatch):
    import sys
    import types

    class FakeSpiDev:
        def __init__(self):
            self.written = []
            self.opened = None

        def open(self, bus, device):
            self.opened = (bus, device)

        def writebytes(self, data):
            self.written.append(data)

        def close(self):
            pass

    monkeypatch.setitem(sys.modules, 'spidev', types.SimpleNamespace(SpiDev=FakeSpiDev))
    monkeypatch.setattr('motor_driver.hardware.os.path.exists', lambda p: p == '/dev/spidev0.1')
    port = SpidevPort(0, 1, 2_000_000)
    dev = port._spi
    assert dev.opened == (0, 1) and dev.mode == 0 and dev.max_speed_hz == 2_000_000
    port.transfer(bytes([0x92, 0x2C]))
    assert dev.written == [[0x92, 0x2C]]


def test_dac_max_caps_every_command_and_bad_caps_are_refused():
    bus = Bus()
    seen = []
    drv = MotorDriver(FakeSpi(bus), FakePins(bus), timeout_s=0.5, period_s=0.02,
                      on_output=seen.append, dac_max=300)
    drv.start()
    drv.command(1023, -450, stamp_s=1.0)     # a rogue publisher: written at the cap
    drv.command(299, 300, stamp_s=1.01)      # at or below the cap: as given
    assert [(o.dac_a, o.dac_b) for o in seen[1:]] == [(300, 300), (299, 300)]
    assert seen[1].pins['dir_front_right'] == HIGH       # the sign still picks reverse
    for bad in (0, 1024):
        with pytest.raises(ValueError, match='value_max'):
            MotorDriver(FakeSpi(bus), FakePins(bus), timeout_s=0.5, period_s=0.02,
                        dac_max=bad)
