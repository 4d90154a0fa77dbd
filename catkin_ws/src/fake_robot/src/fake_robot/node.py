"""fake_robot: the hardware stand-in of the simulation.

Replaces the Reach receiver, the Razor IMU, motor_driver and the motors, so every real node
runs unchanged (docs/interfaces.md):

* reads ``steering_topic`` (std_msgs/Int16MultiArray ``[left, right]`` DAC values), or
  ``cmd_vel`` directly with ``~input: cmd_vel``, and integrates the plant of
  :mod:`p2p_nav_core.sim.plant` at a fixed step ``~step_s`` (0.01 s);
* serves Reach-like NMEA (GGA + RMC, GN talker, CRLF) at ``~gps_rate_hz`` on a TCP server
  at ``~gps_host:~gps_port`` to every connected client (reach_rs_driver connects to it);
  with ``~gps_send_gst`` each epoch with a position also gets a GST after its GGA and RMC,
  as a receiver sends it: the model's own noise sigma (``~gps_fix_noise_m`` in RTK fix,
  ``~gps_float_noise_m`` in float) for latitude, longitude and both ellipse axes, twice
  it for the altitude (the Reach RTK spec: 7 mm horizontal, 14 mm vertical); a ``jump``
  keeps the fix sigma, as a receiver does not know it is displaced;
* publishes ``imu`` (sensor_msgs/Imu, ``~imu_rate_hz``; yaw in ENU, so imu_driver reads it
  with ``~yaw_offset_rad`` 0), ``ground_truth`` (nav_msgs/Odometry in ``map``, evaluation
  only) and ``sim_gps_event`` (std_msgs/Header, latched: ``frame_id`` = the GPS state
  fix / float / no_fix / outage, ``stamp`` = when it began);
* with ``/use_sim_time`` it owns ``/clock`` (the one absolute name: the ROS sim clock is
  global by definition): every step advances sim time by ``~step_s``, paced at ``~speedup``
  times wall time, and ``/clock`` is published every ``~clock_period_s`` (0.05 s: each
  /clock message costs every node CPU, and the graph's timers need no finer tick). Wall
  time is used ONLY for that pacing; stamps, NMEA UTC times and event windows are sim
  time. Without ``/use_sim_time`` the plant steps at the same fixed
  step paced by wall time, and stamps are ROS (wall) time.

Stale commands: if ``steering_topic`` goes silent the motors keep the last DAC values, as
the real motor drivers hold the DAC output. Protection against a dead command source is
drive_controller's ``~cmd_timeout_s`` (and motor_driver's watchdog on the robot), not the
plant: a sim that stopped by itself would hide a missing timeout.

The map datum is the first point of ``~track_file`` unless ``~datum_lat``/``~datum_lon``
are set, the same rule as point_creator. GPS event windows (``~gps_events``) are timed from
the first non-zero motor command, so they land mid-run however long the graph takes to
start.

Why a loop and not a rospy.Timer: this node IS the clock. A sim-time Timer would wait for
the /clock it is meant to publish; so ``spin()`` steps the plant in the main thread, paced
by wall time, and the callbacks only store the latest command.

Pacing on the graph (``~sync_topics``, ``~sync_max_lag_s``, ``~sync_max_wait_s``): sim time
waits while a node whose output fake_robot sees lags behind it; see ``_wait_for_graph``.
Start (``~wait_for_subscribers``, ``~wait_for_advertised``, ``~wait_for_gps_client``,
``~wait_for_subscribers_s``): the clock stays at the start until the named nodes
(sim_monitor, a recorder) are connected to ``ground_truth``, the named topics and services
are advertised (sim.launch names one of each node it starts, advertised late in its
start-up) and, when asked, the GPS driver is connected, then advertises ``sim_ready``
(std_msgs/Header, latched); a node of another
namespace (``/robot2/sim_monitor``) counts once the master lists it as a subscriber of that
namespace's ``ground_truth``, which has a publisher.

A fleet (launch/fleet.launch, issue 16): the ROS sim clock is one for the whole graph, so
only one fake_robot may publish ``/clock``. With ``~publish_clock: false`` (and
``/use_sim_time``) this one FOLLOWS it instead: it steps its plant, at the same fixed step,
up to the time on ``/clock`` (several steps at once when it was not scheduled), and stamps
with the same step times, so every robot is in lock step with the clock. It does not pace:
the clock owner does, on every robot's outputs (absolute names in its ``~sync_topics``,
e.g. ``/robot2/ground_truth``, ``/robot2/fix``: a follower that lags publishes them late,
and the clock waits for it), and it waits at the start for every robot's monitor (absolute
names in its ``~wait_for_subscribers``). Every fake_robot of a fleet must have the same
``~start_time_unix_s`` and ``~step_s`` (one sim.yaml).

Faults (issue 7): ``~gps_events`` also take ``jump`` (a fix displaced by dx_m/dy_m),
``empty`` (sentences with every field empty) and ``disconnect`` (the NMEA server is gone:
clients closed, connections refused, back on the same port at the end); ``~imu_events``
(same form) break the IMU output: ``silence``, ``stale_stamp``, ``zero_quaternion``,
``non_unit_quaternion``, ``no_orientation``. A fault can also be injected while running by
publishing a YAML mapping on ``sim_fault`` (std_msgs/String), e.g. ``{type: outage,
duration_s: 1.0}``: it starts at the next plant step. Every window, scheduled or injected,
is announced on ``sim_fault_event`` (std_msgs/Header: ``frame_id`` "<type> start" or
"<type> end", ``stamp`` = the sim time it took effect).

Extra outputs beyond docs/interfaces.md: ``sim_gps_event`` (above), ``sim_fault_event``
and the private param ``~gps_port_bound`` (the NMEA port actually bound; useful with
``~gps_port: 0``).
"""
import math
import threading
import time

import rosgraph
import rospy
import yaml
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import Imu
from std_msgs.msg import Header, Int16MultiArray, String

from p2p_nav_core.geo.angles import yaw_to_quaternion
from p2p_nav_core.geo.geodesy import GeodesyError, LocalFrame
from p2p_nav_core.geo.waypoints import WaypointError, load_waypoints
from p2p_nav_core.nmea.write import with_checksum
from p2p_nav_core.sim.plant import (DiffDrivePlant, GpsEvent, GpsModel, ImuModel, SimRandom,
                                    StateHistory, gps_sentences, start_pose)
from p2p_nav_runtime.master_watch import PARAM_NAME as MASTER_WATCH_PARAM
from p2p_nav_runtime.params import ParamError

from fake_robot.config import parse_fault, read_config, unread_params
from fake_robot.nmea_server import KEEPALIVE_LINE, NmeaServer, keepalive_due

NS_PER_S = 1000000000
START_POLL_S = 0.1           # wall time between two looks at the graph while it starts
KEEPALIVE_S = 0.3            # wall time of NMEA silence after which a keep-alive line goes out
GRAVITY_MPS2 = 9.80665
# Razor-like fixed covariances for what the plant does not model (roll, pitch, accel).
ROLL_PITCH_VAR_RAD2 = 0.0025
ACCEL_VAR_MPS2_2 = 0.04


class FakeRobot:
    """The plant, its sensors and the clock, stepped in :meth:`run`."""

    BAD_INPUT = (WaypointError, GeodesyError, ValueError)   # the track file, the datum

    def __init__(self, runtime):
        asked = {MASTER_WATCH_PARAM}     # the runtime reads it for every node

        def get(name, default):
            asked.add(name)
            return rospy.get_param('~' + name, default)

        self.cfg = read_config(get)
        cfg = self.cfg
        ns = rospy.get_name().rstrip('/') + '/'
        for name in unread_params([n[len(ns):] for n in rospy.get_param_names()
                                   if n.startswith(ns)], asked):
            # a twin file's typo would otherwise run the default model without a word
            rospy.logwarn('fake_robot: ~%s is not a parameter of fake_robot: ignored '
                          '(config/sim.yaml lists them all)', name)
        track = load_waypoints(cfg.track_file)
        if cfg.datum_lat is not None:
            self.frame = LocalFrame(cfg.datum_lat, cfg.datum_lon)
        else:
            self.frame = LocalFrame(*track.first)
        track_xy = self.frame.points_to_local(track.latlon)
        try:
            x0, y0, th0 = start_pose(track_xy, cfg.start_offset_m, cfg.start_yaw_rad,
                                     start_station_m=cfg.start_station_m)
        except ValueError as e:
            if not str(e).startswith('start_'):
                raise                           # the track itself (no length)
            raise ParamError(f'~{e} ({cfg.track_file})') from None

        self.use_sim_time = bool(rospy.get_param('/use_sim_time', False))
        self.speedup = cfg.speedup
        if not self.use_sim_time and self.speedup != 1.0:
            rospy.logwarn('fake_robot: ~speedup %.3g needs /use_sim_time; running at 1',
                          self.speedup)
            self.speedup = 1.0

        self.plant = DiffDrivePlant(cfg.plant, x0, y0, th0, t_s=0.0)
        self.rnd = SimRandom(cfg.seed)
        self.gps = GpsModel(cfg.gps, self.rnd.gps)
        self.imu = ImuModel(cfg.imu, self.rnd.imu)
        self.history = StateHistory(max(1.0, 2.0 * cfg.gps.latency_s))
        self.history.append(self.plant.state)
        self.step_ns = int(round(cfg.plant.step_s * NS_PER_S))
        self.t0_ns = int(round(cfg.start_time_unix_s * NS_PER_S))
        self.gps_every = cfg.period_steps(cfg.gps_rate_hz)
        self.imu_every = cfg.period_steps(cfg.imu_rate_hz)
        self.truth_every = cfg.period_steps(cfg.ground_truth_rate_hz)
        self.clock_every = max(1, int(round(cfg.clock_period_s / cfg.plant.step_s)))
        self.k = 0
        self.motion_t_s = None          # plant time of the first non-zero command
        self.gps_status = None                      # the GPS state at the last epoch
        self._step_gps_status = None                # ... at the last plant step
        self._link_lock = threading.Lock()          # that one against the keep-alive
        # Fault windows on the event clock: scheduled ones now, injected ones as they come.
        self.imu_faults = list(cfg.imu_events)
        self._windows = [[e, False, False] for e in cfg.gps.events + cfg.imu_events]
        self._pending_faults = []
        self._imu_frozen_stamp = None
        self._last_imu_stamp = None

        self._lock = threading.Lock()
        self._cmd = None                # ('dac', l, r) or ('twist', v, omega)
        self._cmd_count = 0

        try:
            self.server = NmeaServer(cfg.gps_host, cfg.gps_port)
        except OSError as e:
            raise ParamError(f'~gps_port: cannot listen on {cfg.gps_host}:{cfg.gps_port} '
                              f'({e.strerror or e}); is another fake_robot running?') from None
        rospy.set_param('~gps_port_bound', self.server.port)

        if not self.use_sim_time and not cfg.publish_clock:
            rospy.logwarn('fake_robot: ~publish_clock false needs /use_sim_time; ignored')
        self.follower = self.use_sim_time and not cfg.publish_clock
        self.pub_clock = (rospy.Publisher('/clock', Clock, queue_size=10)
                          if self.use_sim_time and not self.follower else None)
        self._clock_ns = None           # follower: the latest /clock
        self._clock_event = threading.Event()
        if self.follower:
            rospy.Subscriber('/clock', Clock, self._on_clock, queue_size=1, tcp_nodelay=True)
        self.pub_imu = rospy.Publisher('imu', Imu, queue_size=10)
        # ground_truth is what runs are judged and recorded on: its outgoing queue holds
        # 2 s of wall time (at the speedup), so that a busy subscriber is late, not lossy
        self.pub_truth = rospy.Publisher(
            'ground_truth', Odometry,
            queue_size=max(10, int(math.ceil(2.0 * cfg.ground_truth_rate_hz * cfg.speedup))))
        self.pub_event = rospy.Publisher('sim_gps_event', Header, queue_size=10, latch=True)
        self.pub_fault = rospy.Publisher('sim_fault_event', Header, queue_size=20)
        rospy.Subscriber('sim_fault', String, self._on_fault, queue_size=10)
        if cfg.input == 'cmd_vel':
            rospy.Subscriber('cmd_vel', Twist, self._on_twist, queue_size=1, tcp_nodelay=True)
        else:
            rospy.Subscriber('steering_topic', Int16MultiArray, self._on_steering, queue_size=1,
                             tcp_nodelay=True)
        # Pacing on the graph (sim time only, by the clock's owner): see _wait_for_graph.
        self.sync_max_lag_steps = (int(round(cfg.sync_max_lag_s / cfg.plant.step_s))
                                   if self.pub_clock is not None and cfg.sync_max_lag_s > 0
                                   else 0)
        self._beats = {}
        self._beat_event = threading.Event()
        self._input_topic = 'cmd_vel' if cfg.input == 'cmd_vel' else 'steering_topic'
        if self.sync_max_lag_steps:
            for topic in cfg.sync_topics:
                self._beats[topic] = Heartbeat(topic)
                if topic != self._input_topic:     # that one beats in its own callback
                    rospy.Subscriber(topic, rospy.AnyMsg, self._on_beat, callback_args=topic,
                                     queue_size=1)
        # The server is closed when run() returns, not in a shutdown hook: without the node
        # runner's QuickExit, rospy's signal handler runs the hooks in the main thread,
        # maybe inside a step's broadcast(), whose lock close() takes (a deadlock).
        if self.pub_clock is not None:
            self.pub_clock.publish(Clock(clock=self._stamp()))
        rospy.loginfo('fake_robot: start (%.3f, %.3f) m, heading %.1f deg in map (datum %.8f, '
                      '%.8f); NMEA on %s:%d at %g Hz; input %s; seed %d; %s',
                      x0, y0, math.degrees(th0), self.frame.datum_lat, self.frame.datum_lon,
                      cfg.gps_host, self.server.port, cfg.gps_rate_hz, cfg.input, cfg.seed,
                      'sim time, following /clock' if self.follower else
                      f'sim time x{self.speedup:g}' if self.use_sim_time else 'wall time')

    # -- callbacks: store the latest command only ---------------------------------------

    def _on_steering(self, msg):
        data = list(msg.data)
        if len(data) != 2:
            rospy.logwarn_throttle(5.0, 'fake_robot: steering_topic needs data = [left, right], '
                                        'got %d values; ignored', len(data))
            return
        with self._lock:
            self._cmd = ('dac', float(data[0]), float(data[1]))
            self._cmd_count += 1
        self._on_beat(None, self._input_topic)

    def _on_twist(self, msg):
        v, om = msg.linear.x, msg.angular.z
        if not (math.isfinite(v) and math.isfinite(om)):
            rospy.logwarn_throttle(5.0, 'fake_robot: non-finite cmd_vel (%r, %r); stopping', v, om)
            v, om = 0.0, 0.0
        with self._lock:
            self._cmd = ('twist', v, om)
            self._cmd_count += 1
        self._on_beat(None, self._input_topic)

    def _on_clock(self, msg):
        with self._lock:
            self._clock_ns = msg.clock.to_nsec()
        self._clock_event.set()

    def _on_fault(self, msg):
        try:
            d = yaml.safe_load(msg.data)
            parse_fault(d, 0.0)                      # check it now; it starts at the next step
        except (yaml.YAMLError, ValueError, TypeError) as e:
            rospy.logerr('fake_robot: sim_fault refused: %s', e)
            return
        with self._lock:
            self._pending_faults.append(d)

    def _start_pending_faults(self, t_s):
        with self._lock:
            pending, self._pending_faults = self._pending_faults, []
        for d in pending:
            if self.motion_t_s is None:
                rospy.logwarn('fake_robot: sim_fault %s ignored: the robot has not moved yet '
                              '(faults are timed from the first motion)', d)
                continue
            fault = parse_fault(d, self._event_clock(t_s))
            if isinstance(fault, GpsEvent):
                self.gps.add_event(fault)
            else:
                self.imu_faults.append(fault)
            self._windows.append([fault, False, False])
            rospy.loginfo('fake_robot: fault injected: %s', d)

    def _announce_windows(self, t_s, stamp):
        t_run = self._event_clock(t_s)
        if t_run is None:
            return
        for w in self._windows:
            fault, started, ended = w
            if not started and t_run >= fault.start_s:
                w[1] = True
                self.pub_fault.publish(Header(stamp=stamp, frame_id=f'{fault.kind} start'))
            if not ended and t_run >= fault.start_s + fault.duration_s:
                w[2] = True
                self.pub_fault.publish(Header(stamp=stamp, frame_id=f'{fault.kind} end'))
        self._windows = [w for w in self._windows if not w[2]]

    def _on_beat(self, _msg, topic):
        hb = self._beats.get(topic)
        if hb is None:
            return
        with self._lock:
            hb.last_k = self.k
            if not hb.active:
                hb.active = True
                rospy.loginfo('fake_robot: pacing on %s', topic)
        self._beat_event.set()

    def _wait_for_graph(self):
        """Hold sim time while a paced topic lags more than ~sync_max_lag_s behind it.

        At ~speedup x, a node that gets the CPU 0.1 s (wall) late is 0.1 * speedup s late
        in sim time, and its timeouts fire; so sim time waits for the nodes whose output
        it sees (~sync_topics, e.g. cmd_vel and steering_topic), once each has published.
        A topic silent for ~sync_max_wait_s of wall time (a node that stopped publishing,
        a GPS outage) is no longer waited for until it publishes again.
        Returns True when it waited."""
        if not self.sync_max_lag_steps:
            return False
        deadline = None
        waited = False
        while not rospy.is_shutdown():
            with self._lock:
                late = [hb for hb in self._beats.values()
                        if hb.active and self.k - hb.last_k > self.sync_max_lag_steps]
            if not late:
                return waited
            now = time.monotonic()
            if deadline is None:
                deadline = now + self.cfg.sync_max_wait_s
            if now >= deadline:
                with self._lock:
                    for hb in late:
                        hb.active = False
                rospy.loginfo('fake_robot: %s silent for %.1f s (wall); not pacing on it '
                              'until it publishes again', ', '.join(h.topic for h in late),
                              self.cfg.sync_max_wait_s)
                return True
            waited = True
            self._beat_event.clear()
            self._beat_event.wait(min(0.01, deadline - now))
        return waited

    # -- the fixed-step loop ----------------------------------------------------------

    def _stamp(self):
        """Sim time of step k (or ROS wall time without /use_sim_time)."""
        if not self.use_sim_time:
            return rospy.get_rostime()
        ns = self.t0_ns + self.k * self.step_ns
        return rospy.Time(ns // NS_PER_S, ns % NS_PER_S)

    def _apply_command(self):
        with self._lock:
            cmd = self._cmd
        if cmd is None:
            return
        if cmd[0] == 'dac':
            self.plant.set_dac(cmd[1], cmd[2])
            moving = (self.plant.dac_to_speed(cmd[1], 0) != 0.0
                      or self.plant.dac_to_speed(cmd[2], 1) != 0.0)
        else:
            self.plant.set_twist(cmd[1], cmd[2])
            moving = cmd[1] != 0.0 or cmd[2] != 0.0
        if moving and self.motion_t_s is None:
            self.motion_t_s = self.plant.state.t_s
            rospy.loginfo('fake_robot: first motor command; GPS event clock starts')

    def step(self):
        """One plant step and whatever outputs fall due."""
        self._apply_command()
        state = self.plant.step()
        self.history.append(state)
        self.k += 1
        stamp = self._stamp()
        if self.pub_clock is not None and self._is_tick(self.k):
            self.pub_clock.publish(Clock(clock=stamp))
        self._start_pending_faults(state.t_s)
        self._announce_windows(state.t_s, stamp)
        gps_status = self.gps.status(self._event_clock(state.t_s))
        if gps_status != self._step_gps_status:     # from the window's first step on
            with self._link_lock:                   # not in the middle of a keep-alive
                self._step_gps_status = gps_status
        if self.k % self.truth_every == 0:
            self._publish_truth(state, stamp)
        if self.k % self.imu_every == 0:
            self._publish_imu(state, stamp)
        if self.k % self.gps_every == 0:
            self._send_gps(state, stamp)

    def _event_clock(self, t_s):
        return None if self.motion_t_s is None else t_s - self.motion_t_s

    def _send_gps(self, state, stamp):
        cfg = self.cfg
        t_run = self._event_clock(state.t_s)
        status = self._step_gps_status              # this step's, set in step()
        if status != self.gps_status:
            self.pub_event.publish(Header(stamp=stamp, frame_id=status))
            if self.gps_status is not None:
                rospy.loginfo('fake_robot: GPS %s -> %s', self.gps_status, status)
            was, self.gps_status = self.gps_status, status
            if status == 'disconnect':
                self.server.suspend()
            elif was == 'disconnect':
                self._resume_server()
        if status == 'empty':                       # every field empty, valid checksums
            self.server.broadcast((with_checksum('GNGGA' + ',' * 14)
                                   + with_checksum('GNRMC' + ',' * 12)).encode('ascii'))
            return
        epoch = self.history.at(state.t_s - cfg.gps.latency_s)
        sample = self.gps.measure(epoch, t_run)
        if sample is None:
            return                                  # outage: nothing on the wire
        # UTC of the measurement epoch: the sentence arrives latency_s after it.
        utc_s = stamp.to_sec() - (state.t_s - epoch.t_s)
        lat = lon = sigma = None
        if sample.status != 'no_fix':
            try:
                lat, lon = self.frame.to_geodetic(sample.x_m, sample.y_m)
            except GeodesyError as e:
                rospy.logwarn_throttle(5.0, 'fake_robot: cannot convert the GPS position: %s', e)
                return
            if cfg.gps_send_gst:
                sigma = (cfg.gps.float_noise_m if sample.status == 'float'
                         else cfg.gps.fix_noise_m)
        text = gps_sentences(sample, utc_s, lat, lon, cfg.gps_num_sats, cfg.gps_hdop, sigma)
        self.server.broadcast(text.encode('ascii'))

    def _resume_server(self):
        try:
            self.server.resume()
        except OSError as e:
            rospy.logerr_throttle(5.0, 'fake_robot: cannot listen on port %d again: %s',
                                  self.server.port, e)

    def _publish_imu(self, state, stamp):
        yaw, gyro = self.imu.measure(state)
        t_run = self._event_clock(state.t_s)
        kinds = {f.kind for f in self.imu_faults if f.active(t_run)}
        if 'stale_stamp' in kinds:
            if self._imu_frozen_stamp is None:
                self._imu_frozen_stamp = self._last_imu_stamp or stamp
            stamp = self._imu_frozen_stamp
        else:
            self._imu_frozen_stamp = None
        if 'silence' in kinds:
            return
        self._last_imu_stamp = stamp
        p = self.cfg.imu
        m = Imu()
        m.header.stamp = stamp
        m.header.frame_id = self.cfg.imu_frame
        qx, qy, qz, qw = yaw_to_quaternion(yaw)
        if 'zero_quaternion' in kinds:
            qx = qy = qz = qw = 0.0
        elif 'non_unit_quaternion' in kinds:
            scale = max(f.scale for f in self.imu_faults
                        if f.kind == 'non_unit_quaternion' and f.active(t_run))
            qx, qy, qz, qw = (scale * c for c in (qx, qy, qz, qw))
        m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w = qx, qy, qz, qw
        # Yaw variance: the white noise plus the constant bias (what a calibration leaves);
        # a floor of (0.1 deg)^2 so it is never "unknown" (all zero).
        yaw_var = max(p.heading_noise_rad ** 2 + p.heading_bias_rad ** 2, 3.0e-6)
        m.orientation_covariance = [ROLL_PITCH_VAR_RAD2, 0, 0, 0, ROLL_PITCH_VAR_RAD2, 0,
                                    0, 0, yaw_var]
        if 'no_orientation' in kinds:
            m.orientation_covariance[0] = -1.0
        m.angular_velocity.z = gyro
        gyro_var = max(p.gyro_noise_radps ** 2, 1.0e-8)
        m.angular_velocity_covariance = [gyro_var, 0, 0, 0, gyro_var, 0, 0, 0, gyro_var]
        # Body-frame acceleration of the plant: forward dv/dt is not tracked; centripetal
        # v * omega to the left; gravity up.
        m.linear_acceleration.y = state.v_mps * state.omega_radps
        m.linear_acceleration.z = GRAVITY_MPS2
        m.linear_acceleration_covariance = [ACCEL_VAR_MPS2_2, 0, 0, 0, ACCEL_VAR_MPS2_2, 0,
                                            0, 0, ACCEL_VAR_MPS2_2]
        self.pub_imu.publish(m)

    def _publish_truth(self, state, stamp):
        m = Odometry()
        m.header.stamp = stamp
        m.header.frame_id = self.cfg.map_frame
        m.child_frame_id = self.cfg.base_frame
        m.pose.pose.position.x = state.x_m
        m.pose.pose.position.y = state.y_m
        qx, qy, qz, qw = yaw_to_quaternion(state.theta_rad)
        o = m.pose.pose.orientation
        o.x, o.y, o.z, o.w = qx, qy, qz, qw
        m.twist.twist.linear.x = state.v_mps
        m.twist.twist.angular.z = state.omega_radps
        self.pub_truth.publish(m)

    def _wait_for_subscribers(self):
        """Hold the clock at the start until the graph is up.

        That is: every node of ~wait_for_subscribers (a recorder, sim_monitor) connected to
        ground_truth, so that none misses the first motion; every topic or service of
        ~wait_for_advertised advertised (the nodes that start the motion are up); with
        ~wait_for_gps_client, a live client on the NMEA port. Then the run's start in sim
        time does not depend on how long, in wall time, the nodes took to start (times
        ~speedup). After ~wait_for_subscribers_s (wall time) warn and start anyway. Then
        advertise ``sim_ready`` (latched), which a fleet's clock owner waits for: only when
        the gate passed, so that a follower that gave up leaves the owner's own deadline in
        charge."""
        wanted = {rospy.resolve_name(n) for n in self.cfg.wait_for_subscribers}
        names = {rospy.resolve_name(t) for t in self.cfg.wait_for_advertised}
        if (wanted or names or self.cfg.wait_for_gps_client) and \
                not self._hold_start(wanted, names):
            return
        self.pub_ready = rospy.Publisher('sim_ready', Header, queue_size=1, latch=True)
        self.pub_ready.publish(Header(stamp=self._stamp()))

    def _hold_start(self, wanted, names):
        """Wait as _wait_for_subscribers says; True when all came, False when it gave up.

        The master is asked at most every START_POLL_S, and only while something is missing
        that only it can tell."""
        own_ns = rospy.get_namespace()
        elsewhere = {n for n in wanted if rosgraph.names.namespace(n) != own_ns}
        pending = set(names)
        deadline = time.monotonic() + self.cfg.wait_for_subscribers_s
        while not rospy.is_shutdown():
            connected = {row[1] for row in self.pub_truth.impl.get_stats_info()}
            if (elsewhere - connected) or pending:
                state = system_state()
                connected |= subscribed_elsewhere(elsewhere - connected, state)
                pending -= advertised(pending, state)
            missing = [f'{n} on ground_truth' for n in sorted(wanted - connected)]
            missing += [f'{t} advertised' for t in sorted(pending)]
            if self.cfg.wait_for_gps_client and not self.server.live_clients():
                missing.append(f'a client on NMEA port {self.server.port}')
            if not missing:
                seen = ([', '.join(sorted(wanted)) + ' connected to ground_truth'] if wanted
                        else []) + ([', '.join(sorted(names)) + ' advertised'] if names else [])
                if self.cfg.wait_for_gps_client:
                    seen.append('a client on the NMEA port')
                rospy.loginfo('fake_robot: %s; %s', 'ready (the clock owner starts the clock)'
                              if self.follower else 'starting', '; '.join(seen))
                return True
            if time.monotonic() > deadline:
                rospy.logwarn('fake_robot: still no %s after %g s (~wait_for_subscribers_s); '
                              '%s without them', '; '.join(missing),
                              self.cfg.wait_for_subscribers_s,
                              'following the clock' if self.follower else 'starting')
                return False
            time.sleep(START_POLL_S)
        return False

    def _keep_gps_link(self):
        """Send the NMEA clients a $GNTXT line whenever the link has been idle KEEPALIVE_S.

        The whole run, not only at the start: the clock is held by the start gate, by a
        fleet's owner waiting for its robots and by pacing on a lagging graph (up to
        ~sync_max_wait_s, 1 s, as long as reach_rs_driver's ~read_timeout_s), and below
        speedup 1 the 10 Hz of sim time are fewer of wall time; a dropped link would re-open
        after a back-off, a GPS fault the robot never had (see nmea_server.keepalive_due,
        which also keeps the outage and disconnect faults silent). A thread of its own, so
        that neither a slow master call of the gate nor a held step delays it. A receiver
        sends TXT lines too (the driver counts them as ignored); a client that has gone is
        found and dropped by the send. A sim that keeps pace sends ~gps_rate_hz x speedup
        epochs of sentences a second of wall time (10 at speedup 1), so this fires only while
        it is held or stalls, or below 1 / (KEEPALIVE_S ~gps_rate_hz) = 0.33 x at 10 Hz. The GPS
        state it goes by is the last plant step's, set under ``_link_lock``, which the
        check and the send hold: no line goes out from the step an outage or a disconnect
        window begins, between GPS epochs too."""
        while not rospy.is_shutdown() and not self.server.closed:
            with self._link_lock:
                if keepalive_due(self.server.idle_s(), self._step_gps_status, KEEPALIVE_S):
                    self.server.broadcast(KEEPALIVE_LINE)
            time.sleep(KEEPALIVE_S / 3.0)

    def _is_tick(self, k):
        """Whether step ``k`` publishes /clock (when this node owns it)."""
        return k % self.clock_every == 0

    def spin(self):
        """Step at the fixed rate, paced at ~speedup x wall time, until shutdown.

        With /use_sim_time it never bursts to catch up across a tick of /clock. The steps
        between two ticks may catch up (the other nodes see sim time only through /clock;
        what this node publishes meanwhile carries its own stamps, as always at most a tick
        ahead of the last tick). Before the step that publishes the next tick, a pace late
        by more than two steps of wall time (this process was not scheduled) restarts from
        now: that tick goes out late and the next one a whole period after it, so sim time
        pauses with the stall instead of jumping ahead after it (a jump would make every
        node's timer fire late in sim time, and their stop deadlines with it). The check
        used to be made at every step, which every GIL hand-over of this process's
        subscriber threads failed at speedup 20 (two steps are 1 ms of wall time there).
        On wall time the plant catches up for up to 0.25 s, as a real robot keeps moving
        while a node stalls."""
        threading.Thread(target=self._keep_gps_link, name='nmea_keepalive',
                         daemon=True).start()
        self._wait_for_subscribers()
        if self.follower:
            self._follow()
            return
        dt_wall = self.cfg.plant.step_s / self.speedup
        max_behind_s = 2.0 * dt_wall if self.use_sim_time else 0.25
        base_wall = time.monotonic()
        base_k = self.k
        lost_wall_s = 0.0
        while not rospy.is_shutdown():
            if self._wait_for_graph():
                base_wall, base_k = time.monotonic(), self.k
            self.step()
            target = base_wall + (self.k - base_k) * dt_wall
            now = time.monotonic()
            if target > now:
                time.sleep(target - now)
            elif now - target > max_behind_s and (
                    not self.use_sim_time or self._is_tick(self.k + 1)):
                lost_wall_s += now - target
                base_wall, base_k = now, self.k
                if lost_wall_s > 0.25:
                    rospy.logwarn_throttle(30.0, 'fake_robot: cannot keep up with ~speedup '
                                                 '%.3g (CPU?); running slower',
                                           self.speedup)
                    lost_wall_s = 0.0


    def _follow(self):
        """Follower mode: step the plant up to the time on /clock, until shutdown.

        The step k is due when /clock reaches step k's time (``_stamp``), the times the
        clock's owner publishes, so the two stay on the same steps; a follower that was
        not scheduled makes up its steps at once (the owner's pacing on this robot's
        ground_truth and fix holds the clock meanwhile). With ``~clock_period_s`` above the
        step a follower steps a tick's steps at once when the tick comes, so its outputs
        of those steps come together; their stamps are their own steps' times. A clock that
        goes back (another owner started) is not followed backwards: this robot waits until
        the clock is past it again."""
        warned = False
        while not rospy.is_shutdown():
            self._clock_event.wait(0.1)
            self._clock_event.clear()
            with self._lock:
                clock_ns = self._clock_ns
            if clock_ns is None:
                continue
            due_k = (clock_ns - self.t0_ns) // self.step_ns
            if due_k < self.k and not warned:
                warned = True
                rospy.logwarn('fake_robot: /clock went back %.3f s; waiting for it',
                              (self.k - due_k) * self.cfg.plant.step_s)
            while self.k < due_k and not rospy.is_shutdown():
                self.step()

    def run(self):
        """The runner's spin: step until shutdown, then close the NMEA server."""
        try:
            self.spin()
        finally:
            self.server.close()


def system_state():
    """The master's getSystemState() (publishers, subscribers, services), or None (warned)."""
    try:
        return rosgraph.Master(rospy.get_name()).getSystemState()
    except (OSError, rosgraph.MasterException) as e:
        rospy.logwarn_throttle(5.0, 'fake_robot: cannot ask the master: %s', e)
        return None


def subscribed_elsewhere(names, state):
    """Those of the node names ``names`` that ``state`` (system_state()) lists as subscribers.

    A node counts when it subscribes to ``ground_truth`` in its own namespace and that topic
    has a publisher (another robot's sim_monitor in a fleet); none when ``state`` is None."""
    if not names or state is None:
        return set()
    pubs, subs = dict(state[0]), dict(state[1])
    found = set()
    for n in names:
        topic = rosgraph.names.namespace(n) + 'ground_truth'
        if pubs.get(topic) and n in subs.get(topic, ()):
            found.add(n)
    return found


def advertised(names, state):
    """Those of the resolved ``names`` that ``state`` lists as a topic or a service.

    A topic counts when it has a publisher; ``state`` is system_state()'s (publishers,
    subscribers, services), or None: then none."""
    if not names or state is None:
        return set()
    pubs, _, services = state
    return {n for n, nodes in list(pubs) + list(services) if n in names and nodes}


class Heartbeat:
    """The step at which a paced topic last published, and whether it is waited for."""

    def __init__(self, topic):
        self.topic = topic
        self.last_k = 0
        self.active = False

