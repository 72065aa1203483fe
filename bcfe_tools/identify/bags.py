"""ROS bags as logs: ``sensor_msgs/JointState`` of a rosbag2 folder, an ``.mcap`` or ``.db3``
file, or a ROS 1 ``.bag``, read with the pure-Python ``rosbags`` library (no ROS installation).

Every message on the topic (default ``/joint_states``) is one sample: time from its
``header.stamp`` (the bag's receive time where the stamp is zero) in seconds from the first
message, and per joint ``position`` [rad], ``velocity`` [rad/s], ``effort`` [N m] — the units
of the ROS convention (REP 103). The message's joint names are the model's joint names;
where none match exactly, a name that ends with exactly one model joint's name (a prefixed
``ur5e_shoulder_pan_joint`` for ``shoulder_pan_joint``) is mapped to it, with a note. Joints
the model does not have (gripper fingers) are dropped, with a note. The result is the
table of the log format (docs/log-format.md), validated by :func:`.log.read_log` like a CSV.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from bcfe_tools.errors import LogError

DEFAULT_TOPIC = "/joint_states"
BAG_SUFFIXES = (".bag", ".mcap", ".db3")
JOINT_STATE = ("sensor_msgs/msg/JointState", "sensor_msgs/JointState")


def is_bag(path: Path) -> bool:
    """True for a rosbag2 folder (holds ``metadata.yaml``) or a ``.bag``/``.mcap``/``.db3`` file."""
    return (path.is_dir() and (path / "metadata.yaml").is_file()) or path.suffix.lower() in BAG_SUFFIXES


def _reader_paths(path: Path) -> list[Path]:
    if path.suffix.lower() == ".db3" and path.is_file():
        return [path.parent]  # a sqlite3 rosbag2 is read through its folder's metadata.yaml
    return [path]


def _map_names(path: Path, bag_names: list[str], model_names) -> tuple[dict[str, str], list[str]]:
    """bag joint name → model joint name, and the notes on the mapping."""
    notes = []
    if model_names is None:
        return {b: b for b in bag_names}, notes
    model = list(model_names)
    mapping = {b: b for b in bag_names if b in model}
    if not mapping:
        for b in bag_names:
            hits = [m for m in model if b.endswith(m) and (len(b) == len(m) or not b[-len(m) - 1].isalnum())]
            if len(hits) == 1:
                mapping[b] = hits[0]
        if mapping:
            notes.append("bag joint names mapped to the model's by their ending: "
                         + ", ".join(f"{b} → {m}" for b, m in mapping.items()))
    if not mapping:
        raise LogError(f"{path}: none of the bag's joints ({', '.join(bag_names)}) is a joint of the model "
                       f"(its joints: {', '.join(model)})")
    dropped = [b for b in bag_names if b not in mapping]
    if dropped:
        notes.append(f"bag joint(s) {', '.join(dropped)} dropped: not joints of the model")
    return mapping, notes


def read_bag(path: Path, topic: str | None = None, model_names=None):
    """(DataFrame in the log format, notes) from the JointState messages on ``topic``.

    Raises LogError naming the bag and topic: unreadable bag, topic missing or not a
    JointState, messages without position/velocity/effort for a joint, joint sets that
    change between messages, no joint of the model."""
    import pandas as pd
    from rosbags.highlevel import AnyReader

    topic = DEFAULT_TOPIC if topic is None else topic
    if not path.exists():
        raise LogError(f"{path}: log file not found")
    try:
        reader = AnyReader(_reader_paths(path))
        reader.open()
    except Exception as exc:  # rosbags' reader errors: not a bag, truncated, unknown storage
        first = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__
        raise LogError(f"{path}: cannot read the ROS bag (truncated or not a bag?): {first}") from None
    try:
        cons = [c for c in reader.connections if c.topic == topic]
        if not cons:
            states = sorted({c.topic for c in reader.connections if c.msgtype in JOINT_STATE})
            raise LogError(f"{path}: no topic '{topic}' in the bag (JointState topics: "
                           f"{', '.join(states) or 'none'}); give the topic with --topic")
        bad = [c.msgtype for c in cons if c.msgtype not in JOINT_STATE]
        if bad:
            raise LogError(f"{path}: topic '{topic}' holds {bad[0]} messages; expected sensor_msgs/JointState")
        stamps, rows, names = [], [], None
        header_time = True
        for con, t_ns, raw in reader.messages(connections=cons):
            try:
                msg = reader.deserialize(raw, con.msgtype)
            except Exception as exc:
                raise LogError(f"{path}: topic '{topic}', message {len(rows) + 1}: cannot be decoded "
                               f"({str(exc)[:120]})") from None
            these = list(msg.name)
            if names is None:
                names = these
            elif these != names:
                raise LogError(f"{path}: topic '{topic}', message {len(rows) + 1}: joints {these} differ from the "
                               f"first message's {names} (one JointState per sample with the same joints is "
                               f"needed; record the arm's joints on their own topic)")
            for field in ("position", "velocity", "effort"):
                if len(getattr(msg, field)) != len(names):
                    raise LogError(f"{path}: topic '{topic}', message {len(rows) + 1}: '{field}' has "
                                   f"{len(getattr(msg, field))} value(s) for {len(names)} joint(s) (bcfe needs "
                                   f"position [rad], velocity [rad/s] and effort [N m] of every joint)")
            st = msg.header.stamp
            stamp = int(st.sec) * 1_000_000_000 + int(st.nanosec)
            if stamp == 0:
                header_time = False
            stamps.append((stamp, int(t_ns)))
            rows.append(np.concatenate([msg.position, msg.velocity, msg.effort]).astype(float))
    finally:
        reader.close()
    if not rows:
        raise LogError(f"{path}: topic '{topic}' has no messages")
    mapping, notes = _map_names(path, names, model_names)
    k = 0 if header_time else 1
    ns = np.array([s[k] for s in stamps], dtype=np.int64)
    data = np.vstack(rows)
    cols = {"t": (ns - ns[0]).astype(float) * 1e-9}
    m = len(names)
    for i, b in enumerate(names):
        if b in mapping:
            j = mapping[b]
            cols[f"q_{j}"], cols[f"dq_{j}"], cols[f"tau_{j}"] = data[:, i], data[:, m + i], data[:, 2 * m + i]
    notes.insert(0, f"ROS bag, topic {topic}: {len(rows)} JointState messages, time from "
                    f"{'header.stamp' if header_time else 'the bag receive time (header.stamp is zero)'} in s "
                    "from the first message")
    return pd.DataFrame(cols), notes
