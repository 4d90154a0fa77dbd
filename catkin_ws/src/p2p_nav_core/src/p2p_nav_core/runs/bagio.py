"""Runs from rosbags: the one ROS-dependent piece of run evaluation.

``rosbag`` (python3-rosbag) is imported when a bag is read, so logs and tracks need no
ROS at all. Which positions a bag gives (:func:`read_bag_run`):

* ``--topic`` unset: ``ground_truth`` (nav_msgs/Odometry in ``map``, the sim's truth)
  when the bag holds messages on it, else ``fix`` (sensor_msgs/NavSatFix, the GPS);
* a map-frame topic (Odometry, PoseStamped, PointStamped) is put back on Earth with the
  ``map_datum`` (latched NavSatFix, point_creator) recorded in the same namespace, or an
  explicit datum; without either it is refused (a guessed datum would shift the run);
* ``fix`` messages without a fix (status NO_FIX, NaN or (0, 0) lat/lon) are skipped;
* stamps are the header stamps (the bag's receipt time where a header stamp is zero);
* positions received after the first ``track_complete`` = true are left out (the robot
  stands at the end of the track; the time it stands there is not part of the run), and so
  are Odometry positions before the first motion (twist above 0.01 m/s: the sim holds the
  robot at the start until the graph is up), as sim_monitor does (``--no-trim`` keeps
  all);
* the bag's ``reference_path`` (nav_msgs/Path in ``map``) becomes ``Run.track_latlon``:
  the track the robot was given, when no track file is named.

A run split over several files (``rosbag record --split``: ``PREFIX_0.bag``,
``PREFIX_1.bag``, ...) is read as one: name the PREFIX, or list the files.
"""
import glob
import math
import os
import re

import numpy as np

from p2p_nav_core.geo.geodesy import GeodesyError, LocalFrame
from p2p_nav_core.runs.run import ParameterChange, RunError, make_run, run_name

DEFAULT_POSITION_TOPICS = ('ground_truth', 'fix')
_MAP_TYPES = ('nav_msgs/Odometry', 'geometry_msgs/PoseStamped', 'geometry_msgs/PointStamped')
FIX_TYPE = 'sensor_msgs/NavSatFix'        # the message type of fix and map_datum
_CONFIG_TYPE = 'dynamic_reconfigure/Config'
_SPLIT_RE = re.compile(r'_(\d+)\.bag$')
MOVING_MPS = 0.01        # an Odometry twist above this counts as motion (as sim_monitor)


def _rosbag():
    try:
        import rosbag
    except ImportError:
        raise RunError('reading a rosbag needs the ROS Python packages (python3-rosbag): '
                       'source catkin_ws/devel/setup.bash and use /usr/bin/python3') from None
    return rosbag


def expand_bag_paths(spec):
    """The bag files of one run: a file, a comma-separated list, or a split set's PREFIX.

    A PREFIX gives ``PREFIX.bag`` or ``PREFIX_0.bag``, ``PREFIX_1.bag``, ... in numeric
    order; a bag still ``.active`` (not closed cleanly) is refused with the advice to run
    ``rosbag reindex``.
    """
    spec = os.fspath(spec)
    if ',' in spec:
        paths = [p for p in spec.split(',') if p]
        for p in paths:
            if not os.path.isfile(p):
                raise RunError(f'{p}: no such bag file')
        return paths
    if spec.endswith('.active'):
        raise RunError(f'{spec}: the bag is still being recorded, or the recorder was killed '
                       f'before it closed it; run `rosbag reindex {spec}` and use the result')
    if os.path.isfile(spec):
        return [spec]
    parts = [p for p in glob.glob(glob.escape(spec) + '_*.bag') if _SPLIT_RE.search(p)]
    parts = [p for p in parts if _SPLIT_RE.sub('', p) == spec]
    if parts:
        return sorted(parts, key=lambda p: int(_SPLIT_RE.search(p).group(1)))
    if os.path.isfile(spec + '.bag'):
        return [spec + '.bag']
    active = glob.glob(glob.escape(spec) + '*.bag.active')
    if active:
        raise RunError(f'{active[0]}: the bag was not closed cleanly (no index); run '
                       f'`rosbag reindex {active[0]}` and use the result')
    raise RunError(f'{spec}: no such bag file, nor a split set {spec}_0.bag, ...')


def open_bags(paths):
    """The rosbag.Bag of each path, opened for reading.

    Raises RunError naming the file that is unindexed, unreadable or missing (and leaves
    none of the others open)."""
    rosbag = _rosbag()
    bags = []
    try:
        for p in paths:
            try:
                bags.append(rosbag.Bag(p, 'r'))
            except rosbag.ROSBagUnindexedException:
                raise RunError(f'{p}: the bag has no index (the recording was interrupted); '
                               f'run `rosbag reindex {p}`') from None
            except rosbag.ROSBagException as e:
                raise RunError(f'{p}: not a readable rosbag: {e}') from None
            except OSError as e:
                raise RunError(f'{p}: cannot read: {e.strerror or e}') from None
    except RunError:
        for b in bags:
            b.close()
        raise
    return bags


def bag_topics(bags):
    """{topic: (type, message count)} over all bags."""
    out = {}
    for b in bags:
        for name, info in b.get_type_and_topic_info().topics.items():
            t, n = out.get(name, (info.msg_type, 0))
            out[name] = (t, n + info.message_count)
    return out


def match_topic(topics, wanted):
    """The full name in ``topics`` of the topic ``wanted``, or None when there is none.

    Exact when ``wanted`` is absolute, else the one topic whose last components are
    ``wanted`` (``fix`` matches ``/fix`` or ``/robot1/fix``); :class:`RunError` when
    several robots match.
    """
    if wanted.startswith('/'):
        return wanted if wanted in topics else None
    hits = sorted(t for t in topics if t == '/' + wanted or t.endswith('/' + wanted))
    if len(hits) > 1:
        raise RunError(f'several topics match {wanted!r}: {", ".join(hits)}; name one in full '
                       f'(e.g. --topic {hits[0]})')
    return hits[0] if hits else None


def _sibling(topics, topic, name):
    ns = topic.rsplit('/', 1)[0]
    full = f'{ns}/{name}'
    return full if full in topics else None


def message_stamp(msg, t):
    """A message's header stamp (s), or its bag time ``t`` when it has none (or zero)."""
    h = getattr(msg, 'header', None)
    if h is not None and (h.stamp.secs or h.stamp.nsecs):
        return h.stamp.to_sec()
    return t.to_sec()


def _xy(msg):
    if hasattr(msg, 'pose') and hasattr(msg.pose, 'pose'):      # Odometry
        p = msg.pose.pose.position
    elif hasattr(msg, 'pose'):                                  # PoseStamped
        p = msg.pose.position
    else:                                                       # PointStamped
        p = msg.point
    return p.x, p.y


def _check_frame(frame_id, map_frame, topic, path):
    f = (frame_id or '').lstrip('/')
    if f and f != map_frame and not f.endswith('/' + map_frame):
        raise RunError(f'{path}: {topic} is in frame {frame_id!r}, not {map_frame!r}: it cannot '
                       'be placed with map_datum (use --topic fix)')


def valid_fix(msg):
    """Whether a NavSatFix holds a position: a fix status, finite and in range, not 0, 0."""
    lat, lon = msg.latitude, msg.longitude
    return (msg.status.status >= 0 and math.isfinite(lat) and math.isfinite(lon)
            and abs(lat) <= 90.0 and abs(lon) <= 180.0 and not (lat == 0.0 and lon == 0.0))


def _read_datum(bags, topic, path):
    datum = None
    for b in bags:
        for _, msg, _ in b.read_messages(topics=[topic]):
            if not valid_fix(msg):
                continue
            d = (msg.latitude, msg.longitude)
            if datum is None:
                datum = d
            elif max(abs(d[0] - datum[0]), abs(d[1] - datum[1])) > 1e-9:
                raise RunError(f'{path}: {topic} changes within the bag ({datum} -> {d}): '
                               'the map frame moved during the run')
    return datum


def _config_values(msg):
    """{name: value} of a dynamic_reconfigure/Config message."""
    out = {}
    for group in (msg.bools, msg.ints, msg.strs, msg.doubles):
        for p in group:
            out[p.name] = p.value
    return out


def _parameter_changes(bags, topics):
    """The live parameter changes of the bag's ``*/parameter_updates`` topics: each
    message against the one before it on its topic (the first, latched, is the start)."""
    out = []
    for topic, (mtype, _) in sorted(topics.items()):
        if mtype != _CONFIG_TYPE or not topic.endswith('/parameter_updates'):
            continue
        node = topic[:-len('/parameter_updates')].strip('/')
        msgs = sorted(((t.to_sec(), _config_values(m)) for b in bags
                       for _, m, t in b.read_messages(topics=[topic])), key=lambda x: x[0])
        for (_, before), (t, after) in zip(msgs, msgs[1:]):
            diff = tuple((k, before.get(k), v) for k, v in sorted(after.items())
                         if before.get(k) != v)
            if diff:
                out.append(ParameterChange(t, node, diff))
    return out


def read_bag_run(paths, topic=None, name=None, datum=None, trim_at_complete=True,
                 map_frame='map'):
    """A :class:`p2p_nav_core.runs.run.Run` from one bag or a split set (see the module doc).

    ``paths``: a path, a split-set prefix or a list of bag files; ``topic``: the position
    topic (default ``ground_truth``, else ``fix``); ``datum``: (lat, lon) of ``map`` in
    degrees, overriding the bag's ``map_datum``; ``trim_at_complete``: drop the standstill
    before the first motion and after the track was complete (see the module doc);
    ``map_frame``: the frame the map-frame topics must be in.
    """
    if isinstance(paths, (str, os.PathLike)):
        paths = expand_bag_paths(paths)
    paths = [os.fspath(p) for p in paths]
    where = paths[0] if len(paths) == 1 else f'{paths[0]} (+{len(paths) - 1} split files)'
    bags = open_bags(paths)
    try:
        topics = bag_topics(bags)
        if sum(n for _, n in topics.values()) == 0:
            raise RunError(f'{where}: empty bag (no messages at all)')
        listing = ', '.join(sorted(topics)) or 'none'
        if topic:
            chosen = match_topic(topics, topic)
            if chosen is None:
                raise RunError(f'{where}: no topic {topic!r} in the bag (it has: {listing})')
        else:
            chosen = None
            for cand in DEFAULT_POSITION_TOPICS:
                full = match_topic(topics, cand)
                if full is not None and topics[full][1] > 0:
                    chosen = full
                    break
            if chosen is None:
                raise RunError(f'{where}: no positions: neither ground_truth nor fix has '
                               f'messages in the bag (it has: {listing}); choose one with '
                               '--topic')
        mtype, count = topics[chosen]
        if count == 0:
            raise RunError(f'{where}: topic {chosen} is in the bag but has no messages')
        if mtype != FIX_TYPE and mtype not in _MAP_TYPES:
            raise RunError(f'{where}: topic {chosen} is {mtype}; positions must be '
                           f'{FIX_TYPE} or one of {", ".join(_MAP_TYPES)}')

        frame = None
        datum_topic = _sibling(topics, chosen, 'map_datum')
        bag_datum = _read_datum(bags, datum_topic, where) if datum_topic else None
        use_datum = tuple(datum) if datum is not None else bag_datum
        if use_datum is not None:
            try:
                frame = LocalFrame(*use_datum)
            except GeodesyError as e:
                raise RunError(f'{where}: map datum {use_datum}: {e}') from None
        if mtype in _MAP_TYPES and frame is None:
            raise RunError(f'{where}: {chosen} is in the map frame, but the bag has no '
                           'map_datum to place it on Earth: record map_datum, give the datum '
                           '(--datum LAT,LON), or use --topic fix')

        t_complete = None
        complete_topic = _sibling(topics, chosen, 'track_complete')
        if trim_at_complete and complete_topic:
            for b in bags:
                for _, msg, t in b.read_messages(topics=[complete_topic]):
                    if msg.data and (t_complete is None or t.to_sec() < t_complete):
                        t_complete = t.to_sec()

        pts, stamps, recv, moving = [], [], [], []
        for b in bags:
            for _, msg, t in b.read_messages(topics=[chosen]):
                if mtype == FIX_TYPE:
                    if not valid_fix(msg):
                        continue
                    pts.append((msg.latitude, msg.longitude))
                    moving.append(True)
                else:
                    _check_frame(msg.header.frame_id, map_frame, chosen, where)
                    pts.append(_xy(msg))
                    tw = getattr(msg, 'twist', None)
                    moving.append(tw is None or math.hypot(tw.twist.linear.x,
                                                           tw.twist.linear.y) > MOVING_MPS)
                stamps.append(message_stamp(msg, t))
                recv.append(t.to_sec())
        if not pts:
            raise RunError(f'{where}: {chosen} has {count} messages but no valid position '
                           '(no GPS fix?)')
        pts = np.array(pts, dtype=float)
        stamps = np.array(stamps, dtype=float)
        recv = np.array(recv, dtype=float)
        moving = np.array(moving, dtype=bool)
        order = np.argsort(recv, kind='stable')          # split files, several bags
        pts, stamps, recv, moving = pts[order], stamps[order], recv[order], moving[order]
        if trim_at_complete and moving.any() and not moving.all():
            first = int(np.argmax(moving))
            pts, stamps, recv = pts[first:], stamps[first:], recv[first:]
        if t_complete is not None:
            keep = recv <= t_complete
            if not keep.any():
                raise RunError(f'{where}: track_complete was true before the first position on '
                               f'{chosen} (use --no-trim to evaluate anyway)')
            pts, stamps, recv = pts[keep], stamps[keep], recv[keep]
        if mtype != FIX_TYPE:
            lat, lon = frame.to_geodetic(pts[:, 0], pts[:, 1])
            pts = np.column_stack([np.atleast_1d(lat), np.atleast_1d(lon)])

        track = None
        path_topic = _sibling(topics, chosen, 'reference_path')
        if path_topic and frame is not None:
            last = None
            for b in bags:
                for _, msg, _ in b.read_messages(topics=[path_topic]):
                    if msg.poses:
                        last = msg
            if last is not None:
                _check_frame(last.header.frame_id, map_frame, path_topic, where)
                xy = np.array([(p.pose.position.x, p.pose.position.y) for p in last.poses])
                lat, lon = frame.to_geodetic(xy[:, 0], xy[:, 1])
                track = np.column_stack([np.atleast_1d(lat), np.atleast_1d(lon)])
        # A change is known by when the bag received it, a position by its stamp: on the
        # bag's clock each change is matched to the position received nearest to it, and
        # takes that position's stamp (latency between stamp and receipt cancels out).
        changes = [ParameterChange(float(stamps[np.argmin(np.abs(recv - c.t_s))]), c.node,
                                   c.changes) for c in _parameter_changes(bags, topics)]
        return make_run(name or run_name(_SPLIT_RE.sub('.bag', paths[0])), pts, stamps,
                        where, chosen, track, changes)
    finally:
        for b in bags:
            b.close()
