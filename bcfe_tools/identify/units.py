"""Units and types of a log's columns, judged from the signals themselves (docs/log-format.md).

The checks, in the order :func:`bcfe_tools.identify.log.read_log` applies them:

- types: every column numeric (a bool or text column is refused); a ``t`` column of
  datetimes (datetime64, or ISO text) becomes seconds from the first sample, with a note.
- wraps: a position jump of a multiple of 2π that the logged velocity does not explain
  (|Δq − q̇ Δt| > π) is a wrap of a continuous joint's [0, 2π) reading: unwrapped, with a note.
- the derivative ratio r = median |q̇_logged| / |Δq/Δt| over moving samples (common to all
  joints for the time unit): r ≈ 1 is consistent; r ≈ 10³, 10⁶, 10⁹ on every moving joint
  means ``t`` is in ms, µs or ns (converted, with a note); r ≈ 57 means q̇ in deg/s, r ≈ 1/57
  q in degrees (refused); anything else outside [0.5, 2] is refused naming the ratio.
- ranges: |q| beyond the joint's range only where the joint has limits (degrees, refused);
  |q̇| beyond 1.5 × the joint's velocity limit is a hint of deg/s — a model's limit can be
  lower than the arm's — refused unless stronger evidence says rad: the logged torques fit
  the rigid-body model at least 4× better with q, q̇ in rad than in degrees
  (:func:`torque_evidence`); then rad is kept with a warning. Where neither a position nor
  a velocity limit is known the unit cannot be verified: a warning says so.
- ``--units rad`` skips the range hints (the user knows); ``--units deg`` converts q, q̇, q̈
  from degrees first. The derivative ratio is checked either way.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from bcfe_tools.errors import LogError

RATIO_OK = (0.5, 2.0)  # accepted range of the derivative ratio r
TIME_SCALES = {1e3: "ms", 1e6: "µs", 1e9: "ns"}
DEG = 180.0 / np.pi
V_LIMIT_FACTOR = 1.5  # |q̇| beyond this × the velocity limit is refused as deg/s
DIFF_SPAN_S = 0.01  # [s] half-span of the central difference of q (averages encoder steps)


@dataclass(frozen=True)
class Unwrapped:
    """Positions with their 2π wraps removed [rad] (T,), how many jumps were removed, and how
    many other jumps of more than π the velocity does not explain were left as logged."""

    q: np.ndarray
    jumps: int
    other: int = 0


#: A jump is a wrap only if, less its multiple of 2π, the velocity explains it to within this [rad].
WRAP_TOLERANCE = np.pi / 4


def unwrap(q: np.ndarray, dq: np.ndarray, t: np.ndarray) -> Unwrapped:
    """Remove jumps of a multiple of 2π that the velocity does not explain: where
    |Δq − q̇ Δt| > π and |Δq − q̇ Δt − 2π k| ≤ :data:`WRAP_TOLERANCE` for k = round((Δq − q̇ Δt)/2π),
    Δq is replaced by Δq − 2π k. Other unexplained jumps (a reset, logs joined end to end)
    are left as logged and counted in ``other``."""
    dqs = np.diff(q)
    pred = 0.5 * (dq[1:] + dq[:-1]) * np.diff(t)
    k = np.round((dqs - pred) / (2 * np.pi))
    unexplained = np.abs(dqs - pred) > np.pi
    jump = unexplained & (k != 0) & (np.abs(dqs - pred - 2 * np.pi * k) <= WRAP_TOLERANCE)
    other = int((unexplained & ~jump).sum())
    if not jump.any():
        return Unwrapped(q, 0, other)
    corr = np.concatenate([[0.0], np.cumsum(np.where(jump, -2 * np.pi * k, 0.0))])
    return Unwrapped(q + corr, int(jump.sum()), other)


def derivative_ratio(t: np.ndarray, q: np.ndarray, dq: np.ndarray) -> float | None:
    """Median of |q̇_logged| / |Δq/Δt| [-] over samples where the joint moves (a central
    difference over ±``DIFF_SPAN_S`` in samples of the median interval); None without motion.

    Moving: |q̇| above 5 % of its 99th percentile and the position change over the span
    beyond 10 × the smallest position step (so encoder quantisation does not count)."""
    n = t.shape[0]
    step = np.median(np.diff(t))
    # the span in samples is chosen for seconds and for ms alike: at least 2, at most n/20
    k = int(np.clip(round(DIFF_SPAN_S / step) if step < 1.0 else 10, 2, max(n // 20, 2)))
    if n <= 2 * k + 10:
        return None
    dqn = (q[2 * k:] - q[:-2 * k]) / (t[2 * k:] - t[:-2 * k])
    v = dq[k:-k]
    dpos = np.abs(q[2 * k:] - q[:-2 * k])
    steps = np.abs(np.diff(q))
    quantum = float(np.min(steps[steps > 0])) if np.any(steps > 0) else 0.0
    top = float(np.percentile(np.abs(v), 99))
    moving = (np.abs(v) > 0.05 * top) & (dpos > 10 * quantum) & (np.abs(dqn) > 0) & (np.sign(v) == np.sign(dqn))
    if top <= 0 or moving.sum() < 50:
        return None
    return float(np.median(np.abs(v[moving]) / np.abs(dqn[moving])))


def time_scale(path, ratios: dict[str, float]) -> tuple[float, str | None]:
    """(divisor for ``t``, its unit name or None) from the joints' derivative ratios: every
    moving joint at ~10³ (10⁶, 10⁹) means ``t`` is in ms (µs, ns)."""
    if not ratios:
        return 1.0, None
    for scale, unit in TIME_SCALES.items():
        if all(0.5 * scale < r < 2.0 * scale for r in ratios.values()):
            return scale, unit
    return 1.0, None


def check_rate(path, rate: float, ratios: dict[str, float]) -> None:
    """Refuse a ``--rate`` that the data contradict: with t = row / rate, every moving joint's
    q̇ is the same factor k (outside ``RATIO_OK``) times the derivative of q — the rate is off
    by k (the log's rate is about rate × k), not the units of q or q̇."""
    if len(ratios) == 0:
        return
    r = np.array(list(ratios.values()))
    k = float(np.median(r))
    if RATIO_OK[0] <= k <= RATIO_OK[1] or not np.all(np.abs(np.log(r / k)) < np.log(1.5)):
        return
    degrees = ""
    if len(ratios) == 1 and 0.5 * DEG < k < 2.0 * DEG:
        degrees = ", or dq is in deg/s while q is in rad"
    elif len(ratios) == 1 and 0.5 / DEG < k < 2.0 / DEG:
        degrees = ", or q is in degrees while dq is in rad/s"
    raise LogError(f"{path}: with --rate {rate:g} Hz (t = row / rate) every joint's dq is ~{k:.3g}× the time "
                   f"derivative of its q: the sample rate looks like ~{rate * k:.3g} Hz, not {rate:g} Hz"
                   f"{degrees} (give the log's own rate with --rate)")


def check_ratio(path, joint: str, r: float | None) -> None:
    """Refuse a joint whose velocity is not the time derivative of its position."""
    if r is None or RATIO_OK[0] <= r <= RATIO_OK[1]:
        return
    if 0.5 * DEG < r < 2.0 * DEG:
        what = f"column 'dq_{joint}' is about {r:.0f}× the time derivative of 'q_{joint}' — it looks like deg/s " \
               f"while q is in rad; convert dq to rad/s"
    elif 0.5 / DEG < r < 2.0 / DEG:
        what = f"the time derivative of 'q_{joint}' is about {1 / r:.0f}× 'dq_{joint}' — q looks like degrees " \
               f"while dq is in rad/s; convert q to rad"
    else:
        what = f"column 'dq_{joint}' is {r:.3g}× the time derivative of 'q_{joint}' (expected 1: q in rad, " \
               f"dq in rad/s, t in s; a motor-side velocity or a time column in other units?)"
    raise LogError(f"{path}: {what}")


def _model_torque(t: np.ndarray, sig: dict, rb, step: int, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Every ``step``-th sample of the logged joints of ``sig`` with q, q̇ × ``scale`` (the
    other model joints at 0) → (q̇ (T', n) [rad/s], RNEA(q, q̇, q̈) (T', n) [N m]), q̈ the
    derivative of q̇ over those samples' times; ``rb``: the robot's RigidBody."""
    ts = t[::step]
    n = rb.robot.n
    q = np.zeros((ts.shape[0], n))
    dq = np.zeros_like(q)
    for name in sig:
        k = rb.robot.joint_index(name)
        q[:, k] = sig[name]["q"][::step] * scale
        dq[:, k] = sig[name]["dq"][::step] * scale
    from bcfe_tools.control._rigid import inverse_dynamics_rows  # numba: loaded where the model is used

    return dq, inverse_dynamics_rows(rb, q, dq, np.gradient(dq, ts, axis=0))


def torque_evidence(t: np.ndarray, sig: dict, robot, max_samples: int = 2000) -> float | None:
    """How much better the logged torques fit the rigid-body model with q, q̇ read as rad
    than as degrees [-]: the ratio of the residual sums of squares, degrees over rad, of
    τ − RNEA(q, q̇, q̈) after a per-joint Coulomb, viscous and offset fit (least squares,
    at most ``max_samples`` samples, q̈ the derivative of q̇). None when the two readings'
    model torques differ by less than the torque's own spread (no evidence either way).

    ``sig``: joint → {"q", "dq", "tau"} arrays (T,) of the logged joints."""
    from bcfe_tools.dynamics import RigidBody

    step = max(t.shape[0] // max_samples, 1)
    if t[::step].shape[0] < 50:
        return None
    names = list(sig)
    idx = [robot.joint_index(n) for n in names]
    tau = np.column_stack([sig[n]["tau"][::step] for n in names])
    rb = RigidBody(robot)
    costs, models = [], []
    for scale in (1.0, 1.0 / DEG):
        dq, model = _model_torque(t, sig, rb, step, scale)
        model = model[:, idx]
        cost = 0.0
        for c in range(len(names)):
            v = dq[:, idx[c]]
            A = np.column_stack([np.sign(v), v, np.ones_like(v)])
            r = tau[:, c] - model[:, c]
            x, *_ = np.linalg.lstsq(A, r, rcond=None)
            cost += float(np.sum((r - A @ x) ** 2))
        costs.append(cost)
        models.append(model)
    spread = float(np.sum((tau - tau.mean(axis=0)) ** 2))
    if float(np.sum((models[0] - models[1]) ** 2)) < 0.1 * spread or min(costs) <= 0:
        return None
    return costs[1] / max(costs[0], 1e-300)


def torque_scale(t: np.ndarray, sig: dict, robot, joints, max_samples: int = 4000) -> dict[str, float]:
    """joint → the factor s [-] by which its logged torque exceeds what the rigid-body model
    needs: least squares τ ≈ s·RNEA(q, q̇, q̈) + Fc sign(q̇) + Fv q̇ over at most ``max_samples``
    samples (q̈ the derivative of q̇), for the ``joints`` whose model torque tells (the fit explains ≥ half of
    the logged torque's variance, the model torque ≥ :data:`SCALE_EVIDENCE` of it beyond what
    the friction terms alone explain; scale-free); others are left out. A mass-parameter error moves s by
    tens of percent, a torque constant on the wrong side of the gear by the gear ratio.

    ``sig``: joint → {"q", "dq", "tau"} arrays (T,) of the logged joints (q in rad)."""
    from bcfe_tools.dynamics import RigidBody

    step = max(t.shape[0] // max_samples, 1)
    joints = [n for n in joints if n in sig]
    if t[::step].shape[0] < 50 or not joints:
        return {}
    dq, model = _model_torque(t, sig, RigidBody(robot), step)
    out = {}
    for n in joints:
        k = robot.joint_index(n)
        tau, m, v = sig[n]["tau"][::step], model[:, k], dq[:, k]
        if not (np.all(np.isfinite(tau)) and np.all(np.isfinite(m))):
            continue
        total = max(float(np.sum((tau - tau.mean()) ** 2)), 1e-300)
        A = np.column_stack([m, np.sign(v), v])
        x, *_ = np.linalg.lstsq(A, tau, rcond=None)
        explained = 1.0 - float(np.sum((tau - A @ x) ** 2)) / total
        y, *_ = np.linalg.lstsq(A[:, 1:], tau, rcond=None)
        by_friction = 1.0 - float(np.sum((tau - A[:, 1:] @ y) ** 2)) / total
        if explained >= 0.5 and explained - by_friction >= SCALE_EVIDENCE and x[0] != 0.0:
            out[n] = float(x[0])
    return out


SCALE_EVIDENCE = 0.25  # the model torque must explain this share of the logged torque's variance beyond friction
SCALE_LIMIT = 3.0     # a current-derived torque off the model's by more than this factor (or negative) is refused


EVIDENCE_RATIO = 4.0  # torque evidence stronger than this factor wins over the velocity-limit hint


def check_ranges(path, joint: str, q: np.ndarray, dq: np.ndarray, robot, row_text,
                 evidence=None) -> str | None:
    """The unit evidence of a joint's ranges (module docstring): positions beyond a limited
    joint's range are degrees (refused); velocities beyond 1.5 × its velocity limit are a hint
    of deg/s, refused unless the torques fit the rigid-body model in rad ``EVIDENCE_RATIO``
    times better than in degrees (``evidence()``: :func:`torque_evidence`, computed only
    then); a model's velocity limit can be lower than the arm's. Returns a warning (units
    not verifiable, or the hint overruled), else None."""
    lim_q, lim_v = np.inf, np.inf
    if robot is not None:
        k = robot.joint_index(joint)
        lim_q = max(abs(robot.lower[k]), abs(robot.upper[k]))
        lim_v = float(robot.velocity_limit[k])
    else:
        lim_q = 2 * np.pi + 0.5  # no model: a revolute joint's reading beyond one turn
    if np.isfinite(lim_q):
        i = int(np.argmax(np.abs(q)))
        if abs(q[i]) > lim_q + 0.2:
            raise LogError(f"{path}: column 'q_{joint}', {row_text(i)}: {q[i]:.6g} rad is beyond the joint's "
                           f"range (±{lim_q + 0.2:.3g} rad) — the log looks like it is in degrees; convert to rad "
                           f"or pass --units deg")
    if np.isfinite(lim_v):
        i = int(np.argmax(np.abs(dq)))
        if abs(dq[i]) > V_LIMIT_FACTOR * lim_v:
            ratio = evidence() if evidence is not None else None
            if ratio is not None and ratio >= EVIDENCE_RATIO:
                return (f"dq_{joint} reaches {abs(dq[i]):.3g} rad/s, {abs(dq[i]) / lim_v:.2g}× the model's velocity "
                        f"limit ({lim_v:.3g} rad/s), a hint of deg/s; but the logged torques fit the rigid-body "
                        f"model {ratio:.3g}× better in rad than in degrees, so rad/s is kept (the model's limit is "
                        f"lower than the arm's?)")
            known = ("" if ratio is None else f"; the torques fit the model only {ratio:.2g}× better in rad")
            raise LogError(f"{path}: column 'dq_{joint}', {row_text(i)}: {dq[i]:.6g} rad/s is beyond "
                           f"{V_LIMIT_FACTOR:g}× the joint's velocity limit ({lim_v:.3g} rad/s) — the log looks "
                           f"like it is in deg/s{known}; convert to rad/s, pass --units deg, or --units rad if it "
                           f"is rad/s (a model's limit lower than the arm's)")
    if not np.isfinite(lim_q) and not np.isfinite(lim_v):
        return (f"joint '{joint}' has neither a position nor a velocity limit in the model: the units of "
                f"q_{joint}/dq_{joint} could not be verified (the same numbers in degrees would pass; make sure "
                f"they are rad and rad/s)")
    return None


def check_dtype(frame, col: str, path) -> None:
    """LogError for a column whose dtype is bool or a date/time (numbers or text are read on)."""
    import pandas as pd

    s = frame[col]
    if pd.api.types.is_bool_dtype(s):
        raise LogError(f"{path}: column '{col}' holds true/false values (dtype bool); expected numbers "
                       f"({'s' if col == 't' else 'rad, rad/s, N m'})")
    if pd.api.types.is_datetime64_any_dtype(s) or pd.api.types.is_timedelta64_dtype(s):
        raise LogError(f"{path}: column '{col}' holds dates/times (dtype {s.dtype}); expected numbers")


def datetime_seconds(frame, path) -> tuple[np.ndarray | None, str | None]:
    """``t`` as seconds from the first sample when it holds datetimes or durations (dtype
    datetime64/timedelta64, or ISO-8601 text), with a note; (None, None) otherwise."""
    import pandas as pd

    s = frame["t"]
    if pd.api.types.is_datetime64_any_dtype(s) or pd.api.types.is_timedelta64_dtype(s):
        kind = str(s.dtype)
    elif _is_text(s) and len(s) and isinstance(s.iloc[0], str) and not _is_number(s.iloc[0]):
        try:
            s = pd.to_datetime(s, format="ISO8601")
        except (ValueError, TypeError):
            return None, None
        kind = "ISO-8601 date-time text"
    else:
        return None, None
    if s.isna().any():
        i = int(np.flatnonzero(s.isna().to_numpy())[0])
        raise LogError(f"{path}: column 't', row {i + 1}: empty time value")
    ns = (s - s.iloc[0]).to_numpy().astype("timedelta64[ns]").astype(np.int64)
    return ns.astype(float) * 1e-9, f"column 't' holds {kind}: converted to seconds from the first sample"


def _is_text(s) -> bool:
    """True for a column of text, whatever pandas' dtype for it: ``object`` (pandas 2) or the
    ``str``/``string`` dtypes (pandas 3, or with a pyarrow string backend)."""
    import pandas as pd

    return s.dtype == object or pd.api.types.is_string_dtype(s.dtype)


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False
