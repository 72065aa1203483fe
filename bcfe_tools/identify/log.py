"""The one log format of bcfe, for the simulator and for real robots (docs/log-format.md).

A log is a table, CSV or Parquet, with a time column ``t`` [s] and for every logged joint,
named as in the robot model (a ROS bag's JointState messages become this table, :mod:`.bags`):

    q_<joint> [rad], dq_<joint> [rad/s], tau_<joint> [N m] (actuator torque)
    optional: ddq_<joint> [rad/s²], temp_<joint> [°C]

:func:`read_log` validates everything once (columns, joint names, finite values, strictly
increasing time, enough samples, units: :mod:`.units`) and raises
:class:`~bcfe_tools.errors.LogError` naming the file, column and row.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bcfe_tools.errors import LogError
from bcfe_tools.identify import units

REQUIRED = ("q", "dq", "tau")
OPTIONAL = ("ddq", "temp")
CURRENT = "i"  # i_<joint> [A]: motor current, with torque constants instead of tau_<joint>
MIN_SAMPLES = 100
MAX_COLUMNS = 10_000  # a wider header is refused before it is parsed (a 7-joint log has about 40)
RATE_RANGE = (1.0, 1e6)  # [Hz] plausible sample rates of a robot log (--rate)
UNITS = ("auto", "rad", "deg")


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
        notes: conversions made on reading (time unit, datetimes, unwrapped 2π jumps).
        warnings: what could not be checked on reading (e.g. units of an unlimited joint).
    """

    t: np.ndarray
    joints: dict[str, JointLog]
    source: str = ""
    sweep: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()
    warnings: tuple[str, ...] = ()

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


def _read_table(path: Path, topic: str | None = None, model_names=None):
    """(DataFrame, notes) of a CSV, Parquet or ROS bag log."""
    import pandas as pd

    from bcfe_tools.identify import bags

    if bags.is_bag(path):
        return bags.read_bag(path, topic, model_names)
    if topic is not None:
        raise LogError(f"{path}: --topic is for ROS bags (.bag, .mcap, a rosbag2 folder); this log is a table")
    if not path.is_file():
        raise LogError(f"{path}: log file not found")
    suffix = path.suffix.lower()
    if suffix not in (".csv", ".parquet", ".pq"):
        raise LogError(f"{path}: unsupported log file type '{path.suffix}' (expected .csv, .parquet, or a ROS bag: "
                       f".bag, .mcap, a rosbag2 folder)")
    if path.stat().st_size == 0:
        raise LogError(f"{path}: the log file is empty")
    notes: list[str] = []
    sep, decimal = ",", "."
    if suffix == ".csv":
        header, sep = _csv_header(path)
        _unique_columns(path, header)  # before pandas renames a repeated 'q_j' to 'q_j.1'
        if sep != ",":
            decimal = _decimal_mark(path, sep)
            notes.append(f"columns separated by '{sep}'" + (", decimal comma" if decimal == "," else ""))
    try:
        if suffix == ".csv":
            frame = pd.read_csv(path, sep=sep, decimal=decimal)
        else:
            frame = pd.read_parquet(path)
    except pd.errors.EmptyDataError:
        raise LogError(f"{path}: the log file is empty (no header row)") from None
    except Exception as exc:  # parser errors: truncated parquet, ragged CSV, ...
        first = str(exc).strip().splitlines()[0][:200] if str(exc).strip() else type(exc).__name__
        raise LogError(f"{path}: cannot read the log (truncated or corrupt file?): {first}") from None
    if suffix != ".csv":
        _unique_columns(path, [str(c) for c in frame.columns])
    return frame, notes


SEPARATORS = (",", ";", "\t")


def _csv_header(path: Path) -> tuple[list[str], str]:
    """(column names of the header, separator): ',' unless the header line holds none and
    ';' or a tab splits it (a spreadsheet's export)."""
    import csv

    try:
        with open(path, newline="", encoding="utf-8", errors="replace") as fh:
            line = fh.readline()
    except OSError:
        return [], ","  # the reader reports it
    sep = ","
    if "," not in line:
        sep = max(SEPARATORS, key=line.count) if any(c in line for c in SEPARATORS) else ","
    try:
        return [h.strip() for h in next(csv.reader([line], delimiter=sep), [])], sep
    except csv.Error:
        return [], sep


def _decimal_mark(path: Path, sep: str) -> str:
    """',' when the first data row of a ';'- or tab-separated CSV writes numbers with a decimal comma."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        fh.readline()
        row = fh.readline()
    return "," if "," in row and "." not in row else "."


def _unique_columns(path: Path, header: list[str]) -> None:
    """The one duplicate-column check (CSV: the raw header; Parquet: the column names), and
    the width limit: linear in the number of columns."""
    from collections import Counter

    if len(header) > MAX_COLUMNS:
        raise LogError(f"{path}: {len(header)} columns; a log has at most {MAX_COLUMNS} (t and 3 to 5 per joint)")
    counts = Counter(header)
    dup = next((h for h in header if counts[h] > 1), None)
    if dup is not None:
        raise LogError(f"{path}: column '{dup}' appears more than once")


def _raw_csv_field(path: Path, col: str, i: int) -> str | None:
    """The text of data row i (0-based) in column ``col`` of a CSV file (None if unknown)."""
    import csv

    sep = _csv_header(path)[1]
    try:
        with open(path, newline="", encoding="utf-8", errors="replace") as fh:
            rows = csv.reader(fh, delimiter=sep)
            header = [h.strip() for h in next(rows)]
            for k, row in enumerate(rows):
                if k == i:
                    j = header.index(col)
                    return row[j].strip() if j < len(row) else ""
    except (OSError, csv.Error, StopIteration, ValueError):
        return None
    return None


def _shown(raw, path: Path, col: str, i: int) -> str:
    """How a value that is not a finite number reads: 'empty (truncated file?)', 'nan', 'inf', 'abc'."""
    import pandas as pd

    v = raw.iloc[i]
    if v is None or v is pd.NA:
        return "empty (truncated file?)" if path.suffix.lower() == ".csv" else "null (a missing value)"
    if isinstance(v, float) and np.isnan(v):
        if path.suffix.lower() in (".parquet", ".pq"):
            return "NaN or null (a missing value)" if _parquet_null(path, col, i) else "NaN"
        if path.suffix.lower() != ".csv":
            return "NaN"
        text = _raw_csv_field(path, col, i)
        return "empty (truncated file?)" if text == "" else (f"'{text}'" if text is not None else "NaN")
    return f"'{v}'"


def _parquet_null(path: Path, col: str, i: int) -> bool:
    """True where row i of a Parquet column is a null (pandas reads it as NaN)."""
    try:
        import pyarrow.parquet as pq

        return bool(pq.read_table(path, columns=[col]).column(col).is_null()[i].as_py())
    except Exception:  # an unreadable column was reported by the reader already
        return False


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
        what = _shown(raw, path, col, i)
        raise LogError(f"{path}: column '{col}', {_row_text(path, i)}: value {what} is not a finite number "
                       f"({int(bad.sum())} such value(s) in this column)")
    return values


def read_log(path: str | os.PathLike, robot=None, rate: float | None = None,
             torque_constant: dict[str, tuple[float, str]] | None = None, topic: str | None = None,
             units_given: str = "auto") -> Log:
    """Read and validate a log: a CSV or Parquet file, or a ROS bag (:mod:`.bags`).

    Args:
        path: the file (a rosbag2 folder for a bag of several files).
        topic: a ROS bag's JointState topic (default ``/joint_states``); refused for tables.
        units_given: ``auto`` (judged from the data, :mod:`.units`), ``rad`` (the user says
            q, q̇ are rad, rad/s: the range hints are not applied) or ``deg`` (q, q̇, q̈ are
            converted from degrees, with a note).
        robot: a :class:`~bcfe_tools.robot.Robot`; when given, every logged joint must be one
            of its joints and positions are checked against its limits.
        rate: sample rate [Hz] of a log without a ``t`` column (``--rate``): t = i / rate.
        torque_constant: joint → (K_t [N m/A], "motor" | "joint") for logs with motor-current
            columns ``i_<joint>`` [A] instead of ``tau_<joint>``: τ = i K_t (× the model's gear
            ratio for a motor-side constant).

    Raises:
        LogError: missing or unknown columns, unknown joints, NaN/inf, bool or date columns,
            non-increasing or duplicate timestamps, fewer than ``MIN_SAMPLES`` rows, units that
            are not rad, rad/s and s (:mod:`.units`), an empty or unreadable file. The message
            names file, column and row. Conversions made (datetime or ms time, 2π wraps) are
            listed in ``Log.notes``.
    """
    path = Path(path)
    if units_given not in UNITS:
        raise LogError(f"--units must be one of {', '.join(UNITS)}; got '{units_given}'")
    frame, notes = _read_table(path, topic, None if robot is None else robot.joint_names)
    columns = [str(c) for c in frame.columns]
    frame.columns = columns
    if "t" not in columns and rate is None:
        raise LogError(f"{path}: missing time column 't' [s] (columns found: {', '.join(columns[:12])}); "
                       f"for a log sampled at a constant rate give it with --rate HZ")
    if "t" in columns and rate is not None:
        raise LogError(f"{path}: the log has a time column 't'; --rate is only for logs without one")
    names: list[str] = []
    for c in columns:
        if c == "t":
            continue
        prefix, sep, joint = c.partition("_")
        if not sep or prefix not in REQUIRED + OPTIONAL + (CURRENT,) or not joint:
            raise LogError(f"{path}: column '{c}' is not part of the log format "
                           f"(expected t, q_<joint>, dq_<joint>, tau_<joint> or i_<joint>, ddq_<joint>, temp_<joint>)")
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
            if p == "tau" and f"tau_{n}" not in columns and f"{CURRENT}_{n}" in columns:
                if torque_constant is None or n not in torque_constant:
                    raise LogError(f"{path}: joint '{n}' has a motor-current column 'i_{n}' but no torque "
                                   f"constant: give --torque-constant (e.g. {n}=0.1:motor, N m/A)")
                continue
            if f"{p}_{n}" not in columns:
                raise LogError(f"{path}: missing column '{p}_{n}' for joint '{n}' "
                               f"(each joint needs q_, dq_ and tau_ (or i_ with --torque-constant) columns)")
    if len(frame) < MIN_SAMPLES:
        raise LogError(f"{path}: only {len(frame)} rows; at least {MIN_SAMPLES} samples are needed")
    if rate is not None:
        if not (np.isfinite(rate) and RATE_RANGE[0] <= rate <= RATE_RANGE[1]):
            raise LogError(f"--rate must be a robot log's sample rate, {RATE_RANGE[0]:g} to {RATE_RANGE[1]:g} Hz; "
                           f"got {rate:g}")
        t = np.arange(len(frame)) / float(rate)
        notes.append(f"no time column: t = row / {rate:g} Hz (--rate)")
    else:
        t, note = units.datetime_seconds(frame, path)
        if t is None:
            units.check_dtype(frame, "t", path)
            t = _numeric(frame, "t", path)
        else:
            notes.append(note)
    for c in columns:
        if c != "t":
            units.check_dtype(frame, c, path)
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.flatnonzero(dt <= 0)[0]) + 1
        kind = "duplicate" if dt[i - 1] == 0 else "decreasing"
        raise LogError(f"{path}: column 't', {_row_text(path, i)}: {kind} timestamp {t[i]:.6g} s after "
                       f"{t[i - 1]:.6g} s (time must be strictly increasing)")
    sig = {n: {p: _numeric(frame, f"{p}_{n}", path) for p in REQUIRED if f"{p}_{n}" in columns} for n in names}
    for n in names:
        if "tau" not in sig[n]:
            kt, side = torque_constant[n]
            gear = float(robot.gear_ratio[robot.joint_index(n)]) if (robot is not None and side == "motor") else 1.0
            if side == "motor" and robot is None:
                raise LogError(f"{path}: a motor-side torque constant for 'i_{n}' needs the robot model's gear ratio")
            sig[n]["tau"] = _numeric(frame, f"{CURRENT}_{n}", path) * kt * gear
            notes.append(f"tau_{n} = i_{n} × {kt:g} N m/A" + (f" × gear ratio {gear:g} (motor side)" if side == "motor"
                                                                 else " (joint side)"))
        elif f"{CURRENT}_{n}" in columns:
            notes.append(f"i_{n} ignored: the log has tau_{n}")
    if units_given == "deg":
        for n in names:
            sig[n]["q"], sig[n]["dq"] = np.radians(sig[n]["q"]), np.radians(sig[n]["dq"])
        notes.append("q, dq (and ddq) converted from degrees to rad (--units deg)")
    # the time unit first (a few wrap jumps do not move the median ratio), then the wraps
    ratios = {n: r for n in names if (r := units.derivative_ratio(t, sig[n]["q"], sig[n]["dq"])) is not None}
    if rate is not None:
        units.check_rate(path, rate, ratios)
    scale, unit = units.time_scale(path, ratios)
    if unit is not None:
        t = t / scale
        notes.append(f"column 't' is in {unit} (every joint's dq is ~{scale:.0e}× the derivative of q over t): "
                     f"converted to s")
    for n in names:
        w = units.unwrap(sig[n]["q"], sig[n]["dq"], t)
        if w.jumps:
            sig[n]["q"] = w.q
            notes.append(f"q_{n}: {w.jumps} jump(s) of a multiple of 2π that dq_{n} does not explain were "
                         f"unwrapped (a continuous joint read in [0, 2π)?)")
        if w.other:
            notes.append(f"q_{n}: {w.other} jump(s) of more than π rad that dq_{n} does not explain and that are "
                         f"no multiple of 2π were left as logged (a reset, or logs joined end to end?)")
    ratios = {n: r for n in names if (r := units.derivative_ratio(t, sig[n]["q"], sig[n]["dq"])) is not None}
    if unit is None and not ratios and float(np.median(np.diff(t))) >= 0.5:
        raise LogError(f"{path}: column 't': the median sample interval is {np.median(np.diff(t)):.6g} s and no "
                       f"joint moves enough to check the unit — is t in ms? (t must be in s)")
    warnings = []
    evidence: list[float | None] = []  # the torque evidence, computed once if a hint needs it

    def torque_evidence():
        if not evidence:
            evidence.append(units.torque_evidence(t, sig, robot) if robot is not None else None)
        return evidence[0]

    for n in names:
        units.check_ratio(path, n, ratios.get(n))
        if units_given == "auto":
            w = units.check_ranges(path, n, sig[n]["q"], sig[n]["dq"], robot, lambda i: _row_text(path, i),
                                   torque_evidence)
            if w:
                warnings.append(w)
    from_current = [n for n in names if f"tau_{n}" not in columns]
    if from_current and robot is not None:
        _check_current_scale(path, units.torque_scale(t, sig, robot, from_current), robot, torque_constant)
    if units_given == "rad":
        notes.append("q, dq taken as rad, rad/s (--units rad): the model's position and velocity limits are not "
                     "used as unit hints")
    joints = {}
    for n in names:
        opt = {p: (_numeric(frame, f"{p}_{n}", path) if f"{p}_{n}" in columns else None) for p in OPTIONAL}
        if units_given == "deg" and opt["ddq"] is not None:
            opt["ddq"] = np.radians(opt["ddq"])
        joints[n] = JointLog(**sig[n], **opt)
    for arr in [t] + [a for j in joints.values() for a in (j.q, j.dq, j.tau, j.ddq, j.temp) if a is not None]:
        arr.setflags(write=False)
    return Log(t=t, joints=joints, source=str(path), notes=tuple(notes), warnings=tuple(warnings))


def _check_current_scale(path, scale: dict[str, float], robot, torque_constant) -> None:
    """Refuse a current-derived torque (i_<joint> × K_t) that the rigid-body model says is off
    by more than :data:`~.units.SCALE_LIMIT` (:func:`~.units.torque_scale`): a torque constant
    on the wrong side of the gear, in the wrong unit, or a current of the wrong sign."""
    for n, s in scale.items():
        if 1.0 / units.SCALE_LIMIT <= s <= units.SCALE_LIMIT:
            continue
        kt, side = torque_constant[n]
        gear = float(robot.gear_ratio[robot.joint_index(n)])
        hint = ""
        if gear > 1.0 and abs(np.log(abs(s) * (gear if side == "joint" else 1.0 / gear))) < np.log(2.0):
            other = "joint" if side == "motor" else "motor"
            hint = f"; the gear ratio is {gear:g}: did you mean {n}={kt:g}:{other}?"
        raise LogError(f"{path}: column 'i_{n}': i_{n} × {kt:g} N m/A ({side} side) gives {s:.3g}× the torque the "
                       f"robot model needs for the logged motion (expected about 1×: gravity and inertia of "
                       f"{n}){hint} — check --torque-constant (N m/A, :motor or :joint) and the current's sign")
