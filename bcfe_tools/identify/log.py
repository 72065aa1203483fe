"""The one log format of bcfe, for the simulator and for real robots (docs/log-format.md).

A log is a table, CSV or Parquet, with a time column ``t`` [s] and for every logged joint,
named as in the robot model:

    q_<joint> [rad], dq_<joint> [rad/s], tau_<joint> [N m] (actuator torque)
    optional: ddq_<joint> [rad/s²], temp_<joint> [°C]

:func:`read_log` validates everything once (columns, joint names, finite values, strictly
increasing time, enough samples, units that look like degrees) and raises
:class:`~bcfe_tools.errors.LogError` naming the file, column and row.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bcfe_tools.errors import LogError

REQUIRED = ("q", "dq", "tau")
OPTIONAL = ("ddq", "temp")
MIN_SAMPLES = 100
_DEG_LIMIT = 2 * np.pi + 0.5  # [rad] |q| beyond this (without joint limits) looks like degrees


@dataclass(frozen=True)
class JointLog:
    """The logged signals of one joint, arrays of shape (T,).

    Attributes: q [rad], dq [rad/s], tau [N m], ddq [rad/s²] or None, temp [°C] or None.
    """

    q: np.ndarray
    dq: np.ndarray
    tau: np.ndarray
    ddq: np.ndarray | None = None
    temp: np.ndarray | None = None


@dataclass(frozen=True)
class Log:
    """A validated log: time [s] (T,) and the signals of each logged joint.

    Attributes:
        t: sample times [s], strictly increasing, shape (T,).
        joints: joint name → :class:`JointLog`, in the order of the file's columns.
        source: the file it was read from ("" for a log made in memory).
        sweep: for a log made by our sweep, swept joint → facts about its experiment (the
            velocity gain chosen by the damping check); not part of the file format.
    """

    t: np.ndarray
    joints: dict[str, JointLog]
    source: str = ""
    sweep: dict = field(default_factory=dict)

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(self.joints)

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def to_frame(self):
        """The log as a pandas DataFrame in the documented column layout."""
        import pandas as pd

        cols: dict[str, np.ndarray] = {"t": self.t}
        for name, j in self.joints.items():
            cols[f"q_{name}"], cols[f"dq_{name}"], cols[f"tau_{name}"] = j.q, j.dq, j.tau
            if j.ddq is not None:
                cols[f"ddq_{name}"] = j.ddq
            if j.temp is not None:
                cols[f"temp_{name}"] = j.temp
        return pd.DataFrame(cols)


def concat_logs(logs: list[Log]) -> Log:
    """Join logs of the same joints one after another (each log's time shifted to follow)."""
    if not logs:
        raise LogError("no logs to join")
    names = logs[0].joint_names
    ts, off = [], 0.0
    for lg in logs:
        if lg.joint_names != names:
            raise LogError(f"cannot join logs of different joints ({names} vs {lg.joint_names})")
        dt = float(np.median(np.diff(lg.t))) if len(lg) > 1 else 1e-3
        ts.append(lg.t - lg.t[0] + off)
        off = ts[-1][-1] + dt
    joints = {}
    for n in names:
        parts = [lg.joints[n] for lg in logs]
        opt = {k: (np.concatenate([getattr(p, k) for p in parts]) if all(getattr(p, k) is not None for p in parts)
                   else None) for k in OPTIONAL}
        joints[n] = JointLog(*(np.concatenate([getattr(p, k) for p in parts]) for k in REQUIRED), **opt)
    sweep = {k: v for lg in logs for k, v in lg.sweep.items()}
    return Log(t=np.concatenate(ts), joints=joints, sweep=sweep)


def write_log(log: Log, path: str | os.PathLike) -> Path:
    """Write ``log`` as Parquet (``.parquet``) or CSV (``.csv``); returns the path."""
    path = Path(path)
    frame = log.to_frame()
    if path.suffix.lower() == ".parquet":
        frame.to_parquet(path, index=False)
    elif path.suffix.lower() == ".csv":
        frame.to_csv(path, index=False, float_format="%.10g")
    else:
        raise LogError(f"{path}: unsupported log file type '{path.suffix}' (expected .csv or .parquet)")
    return path


def _read_table(path: Path):
    import pandas as pd

    if not path.is_file():
        raise LogError(f"{path}: log file not found")
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet", ".pq"):
        raise LogError(f"{path}: unsupported log file type '{path.suffix}' (expected .csv or .parquet)")
    if path.stat().st_size == 0:
        raise LogError(f"{path}: the log file is empty")
    try:
        if suffix == ".csv":
            frame = pd.read_csv(path)
        else:
            frame = pd.read_parquet(path)
    except pd.errors.EmptyDataError:
        raise LogError(f"{path}: the log file is empty (no header row)") from None
    except Exception as exc:  # parser errors: truncated parquet, ragged CSV, ...
        first = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__
        raise LogError(f"{path}: cannot read the log (truncated or corrupt file?): {first}") from None
    return frame


def _row_text(path: Path, i: int) -> str:
    """Human row reference: data row i (0-based) → 'row i+1' (and the CSV line)."""
    if path.suffix.lower() == ".csv":
        return f"row {i + 1} (line {i + 2})"
    return f"row {i + 1}"


def _numeric(frame, col: str, path: Path) -> np.ndarray:
    import pandas as pd

    raw = frame[col]
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        shown = raw.iloc[i]
        what = "empty (truncated file?)" if (shown is None or (isinstance(shown, float) and np.isnan(shown))) \
            else f"'{shown}'"
        raise LogError(f"{path}: column '{col}', {_row_text(path, i)}: value {what} is not a finite number "
                       f"({int(bad.sum())} such value(s) in this column)")
    return values


def read_log(path: str | os.PathLike, robot=None) -> Log:
    """Read and validate a log file (CSV or Parquet).

    Args:
        path: the file.
        robot: a :class:`~bcfe_tools.robot.Robot`; when given, every logged joint must be one
            of its joints and positions are checked against its limits.

    Raises:
        LogError: missing or unknown columns, unknown joints, NaN/inf, non-increasing or
            duplicate timestamps, fewer than ``MIN_SAMPLES`` rows, values that look like
            degrees, an empty or unreadable file. The message names file, column and row.
    """
    path = Path(path)
    frame = _read_table(path)
    columns = [str(c) for c in frame.columns]
    frame.columns = columns
    if "t" not in columns:
        raise LogError(f"{path}: missing time column 't' [s] (columns found: {', '.join(columns[:12])})")
    names: list[str] = []
    for c in columns:
        if c == "t":
            continue
        prefix, sep, joint = c.partition("_")
        if not sep or prefix not in REQUIRED + OPTIONAL or not joint:
            raise LogError(f"{path}: column '{c}' is not part of the log format "
                           f"(expected t, q_<joint>, dq_<joint>, tau_<joint>, ddq_<joint>, temp_<joint>)")
        if joint not in names:
            names.append(joint)
    if not names:
        raise LogError(f"{path}: no joint columns (expected q_<joint>, dq_<joint>, tau_<joint>)")
    if robot is not None:
        for n in names:
            if n not in robot.joint_names:
                raise LogError(f"{path}: column(s) for joint '{n}', which the model {robot.path.name} does not have "
                               f"(its joints: {', '.join(robot.joint_names)})")
    for n in names:
        for p in REQUIRED:
            if f"{p}_{n}" not in columns:
                raise LogError(f"{path}: missing column '{p}_{n}' for joint '{n}' "
                               f"(each joint needs q_, dq_ and tau_ columns)")
    if len(frame) < MIN_SAMPLES:
        raise LogError(f"{path}: only {len(frame)} rows; at least {MIN_SAMPLES} samples are needed")
    t = _numeric(frame, "t", path)
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        kind = "duplicate" if dt[i - 1] == 0 else "decreasing"
        raise LogError(f"{path}: column 't', {_row_text(path, i)}: {kind} timestamp {t[i]:.6g} s after "
                       f"{t[i - 1]:.6g} s (time must be strictly increasing)")
    joints = {}
    for n in names:
        sig = {p: _numeric(frame, f"{p}_{n}", path) for p in REQUIRED}
        opt = {p: (_numeric(frame, f"{p}_{n}", path) if f"{p}_{n}" in columns else None) for p in OPTIONAL}
        _check_units(path, n, sig["q"], sig["dq"], t, robot)
        joints[n] = JointLog(**sig, **opt)
    for arr in [t] + [a for j in joints.values() for a in (j.q, j.dq, j.tau, j.ddq, j.temp) if a is not None]:
        arr.setflags(write=False)
    return Log(t=t, joints=joints, source=str(path))


def _check_units(path: Path, joint: str, q: np.ndarray, dq: np.ndarray, t: np.ndarray, robot) -> None:
    """Reject positions/velocities that look like degrees (LogError naming column and row)."""
    limit = _DEG_LIMIT
    if robot is not None:
        k = robot.joint_index(joint)
        lim = max(abs(robot.lower[k]), abs(robot.upper[k]))
        if np.isfinite(lim):
            limit = lim + 0.2
    i = int(np.argmax(np.abs(q)))
    if abs(q[i]) > limit:
        raise LogError(f"{path}: column 'q_{joint}', {_row_text(path, i)}: {q[i]:.6g} rad is beyond the joint's "
                       f"range (±{limit:.3g} rad) — the log looks like it is in degrees; convert to rad")
    # a velocity column in deg/s while q is in rad: dq ≈ 57.3 × the derivative of q
    dq_num = np.gradient(q, t)
    moving = np.abs(dq_num) > 1e-3
    if moving.sum() > 50:
        ratio = np.median(np.abs(dq[moving]) / np.abs(dq_num[moving]))
        if 20.0 < ratio < 200.0:
            raise LogError(f"{path}: column 'dq_{joint}' is about {ratio:.0f}× the time derivative of "
                           f"'q_{joint}' — it looks like deg/s; convert to rad/s")
