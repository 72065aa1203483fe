"""Read an identification run folder's residuals and fitted friction (docs/architecture.md).

``residuals.parquet``: one row per friction sample of the constant-velocity sweeps, columns
``joint`` (str), ``t`` [s], ``dq`` [rad/s], ``friction`` [N m], ``model_<m>`` [N m] for
each friction model m identify fitted (``model_static``, ``model_lugre``, ...), ``plateau``
(int), ``settling`` (bool: the start of a plateau, before its steady part; optional, all
False when absent). The residual of model m is ``friction − model_<m>``.
``identification.json``: ``{"robot", "seed", "joints": {joint: {"static": {...}, "lugre":
{...}, "lugre_steady": {...}, ...}}}``, one key per model of :data:`bcfe_tools.friction.MODELS`.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bcfe_tools.errors import RunError
from bcfe_tools.friction import MODELS as FRICTION_MODELS
from bcfe_tools.friction import Params
from bcfe_tools.reading import load_json

COLUMNS = ("joint", "t", "dq", "friction", "plateau")  # + model_<model>


class JointResiduals(NamedTuple):
    """Residual samples of one joint, in time order.

    Attributes:
        joint: joint name; t: time [s] (n,); dq: measured velocity [rad/s] (n,);
        r: residual friction − model [N m] (n,); plateau: plateau id (n,);
        friction: measured friction [N m] (n,) (None when only residuals are known);
        settling: True where the sample lies in a plateau's settling part (n,) (None: unknown,
        every sample steady).
    """

    joint: str
    t: np.ndarray
    dq: np.ndarray
    r: np.ndarray
    plateau: np.ndarray
    friction: np.ndarray | None = None
    settling: np.ndarray | None = None

    def select(self, mask: np.ndarray) -> JointResiduals:
        """The samples where ``mask`` (n,) is True, in time order."""
        pick = (lambda a: None if a is None else a[mask])
        return JointResiduals(self.joint, self.t[mask], self.dq[mask], self.r[mask], self.plateau[mask],
                              pick(self.friction), pick(self.settling))

    def steady(self) -> JointResiduals:
        """The steady samples (settling parts left out)."""
        return self if self.settling is None else self.select(~self.settling)


class IdentificationSummary(NamedTuple):
    """What fit-bound needs from ``identification.json``.

    Attributes:
        robot: robot name or model path; seed: the sweep's seed (None for a log);
        params: joint -> model name (every model of :data:`bcfe_tools.friction.MODELS`) ->
            its parameters, None where identify did not fit it (or not all its parameters);
        temperature: joint -> its ``temperature`` fit (a_coulomb, a_viscous [1/K], their
            standard errors and identified flags, t_ref [°C]) where the log spanned a range;
        breakaway: joint -> (Fs [N m], where it came from) for joints with a LuGre fit
            (``lugre``, else ``lugre_steady``): the static level of the Stribeck curve;
        offset: joint -> the torque offset identify fitted and removed from the residual
            table's ``friction`` column [N m] (``offset.value``; 0 when absent);
        pose_bias: joint -> identify's ``pose_bias`` entry (``load`` [N m], ``fc`` [N m],
            ``one_position``, and the ``assumed`` ``load_coeff`` and ``ripple`` [-];
            :mod:`bcfe_tools.identify.pose_bias`) where it has one.
    """

    robot: str
    seed: int | None
    params: dict[str, dict[str, Params | None]]
    temperature: dict[str, dict] = {}
    breakaway: dict[str, tuple[float, str]] = {}
    offset: dict[str, float] = {}
    pose_bias: dict[str, dict] = {}


def _finite(x) -> bool:
    """``x`` is a finite JSON number (not a boolean)."""
    return not isinstance(x, bool) and isinstance(x, int | float) and math.isfinite(x)


def _params(path: Path, joint: str, model: str, d) -> Params | None:
    if d is None:
        return None
    fm = FRICTION_MODELS[model]
    keys = fm.names
    if not isinstance(d, dict) or any(k not in d for k in keys):
        raise RunError(f"{path}: joints.{joint}.{model} must hold {', '.join(keys)}")
    for k in keys:
        if isinstance(d[k], bool) or not isinstance(d[k], int | float):
            raise RunError(f"{path}: joints.{joint}.{model}.{k} must be a number [SI], got {d[k]!r}")
    try:
        return fm.from_toml(d)
    except (TypeError, ValueError) as exc:
        raise RunError(f"{path}: joints.{joint}.{model}: {exc}") from None


def read_identification(folder: str | os.PathLike) -> IdentificationSummary:
    """Parse ``<folder>/identification.json``; RunError naming the file and key otherwise."""
    path = Path(folder) / "identification.json"
    if not path.is_file():
        raise RunError(f"{path}: not found (expected the output of `bcfe identify` in {folder})")
    doc = load_json(path, RunError, "the identification.json of `bcfe identify`")
    if not isinstance(doc, dict) or not isinstance(doc.get("joints"), dict) or not isinstance(doc.get("robot"), str):
        raise RunError(f"{path}: expected an object with 'robot' (string) and 'joints' (object)")
    params, temps, breakaway, offsets, poses = {}, {}, {}, {}, {}
    for joint, d in doc["joints"].items():
        if not isinstance(d, dict):
            raise RunError(f"{path}: joints.{joint} must be an object")
        params[joint] = {m: _params(path, joint, m, d.get(m)) for m in FRICTION_MODELS}
        fs = _breakaway(path, joint, params[joint]["lugre"], d.get("lugre_steady"))
        if fs is not None:
            breakaway[joint] = fs
        off = d.get("offset")
        value = off.get("value", 0.0) if isinstance(off, dict) else 0.0
        if not _finite(value):
            raise RunError(f"{path}: joints.{joint}.offset.value must be a finite number [N m], got {value!r}")
        offsets[joint] = float(value)
        tf = d.get("temperature")
        if tf is not None:
            keys = ("a_coulomb", "a_viscous", "t_ref", "a_coulomb_identified", "a_viscous_identified")
            if not isinstance(tf, dict) or any(k not in tf for k in keys):
                raise RunError(f"{path}: joints.{joint}.temperature must hold {', '.join(keys)}")
            temps[joint] = tf
        pb = d.get("pose_bias")
        if pb is not None:
            poses[joint] = _pose_bias(path, joint, pb)
    seed = doc.get("seed")
    return IdentificationSummary(doc["robot"], seed if isinstance(seed, int) else None, params, temps, breakaway,
                          offsets, poses)


def _pose_bias(path: Path, joint: str, pb) -> dict:
    """identify's ``pose_bias`` entry: ``load`` and ``fc`` finite numbers ≥ 0 [N m],
    ``one_position`` a boolean; RunError naming the key otherwise."""
    if not isinstance(pb, dict):
        raise RunError(f"{path}: joints.{joint}.pose_bias must be an object")
    for k in ("load", "fc"):
        x = pb.get(k)
        if not (_finite(x) and x >= 0):
            raise RunError(f"{path}: joints.{joint}.pose_bias.{k} must be a finite number ≥ 0 [N m], got {x!r}")
    if not isinstance(pb.get("one_position"), bool):
        raise RunError(f"{path}: joints.{joint}.pose_bias.one_position must be true or false, "
                       f"got {pb.get('one_position')!r}")
    out = {"load": float(pb["load"]), "fc": float(pb["fc"]), "one_position": pb["one_position"]}
    assumed = pb.get("assumed")
    if assumed is not None:  # the typical coefficients identify assumed for its flag
        for key in ("load_coeff", "ripple"):
            x = assumed.get(key) if isinstance(assumed, dict) else None
            if not (_finite(x) and 0 <= x < 1):
                raise RunError(f"{path}: joints.{joint}.pose_bias.assumed.{key} must be a number in [0, 1), got {x!r}")
            out[key] = float(x)
    return out


def _breakaway(path: Path, joint: str, lugre, steady) -> tuple[float, str] | None:
    """(Fs [N m], source) from the joint's LuGre fit, else from its ``lugre_steady`` entry."""
    if lugre is not None:
        return float(lugre.Fs), "lugre.Fs"
    if steady is None:
        return None
    fs = steady.get("Fs") if isinstance(steady, dict) else None
    if not (_finite(fs) and fs > 0):
        raise RunError(f"{path}: joints.{joint}.lugre_steady.Fs must be a finite number > 0 [N m], got {fs!r}")
    return float(fs), "lugre_steady.Fs"


def read_residuals(folder: str | os.PathLike, model: str) -> dict[str, JointResiduals]:
    """Per-joint residuals of ``model`` (a key of :data:`bcfe_tools.friction.MODELS`) from
    ``<folder>/residuals.parquet``."""
    import pandas as pd

    if model not in FRICTION_MODELS:
        raise RunError(f"unknown model '{model}' (expected one of: {', '.join(FRICTION_MODELS)})")
    path = Path(folder) / "residuals.parquet"
    if not path.is_file():
        raise RunError(f"{path}: not found (expected the output of `bcfe identify` in {folder})")
    try:
        df = pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises several types for a corrupt file
        raise RunError(f"{path}: cannot read as Parquet: {str(exc)[:200]}") from None
    need = COLUMNS + (f"model_{model}",)
    missing = [c for c in need if c not in df.columns]
    if missing:
        hint = (f" (identify writes model_<m> for the models it fitted; --model {model} needs an identification "
                f"that fitted it{', i.e. `bcfe identify --asymmetric`' if model == 'asymmetric' else ''})")
        raise RunError(f"{path}: missing column(s) {', '.join(missing)} (expected {', '.join(need)}){hint}")
    if len(df) == 0:
        raise RunError(f"{path}: no rows")
    out = {}
    for joint, g in df.groupby("joint", sort=False):
        g = g.sort_values("t", kind="stable")
        cols = {}
        for c in ("t", "dq", "friction", f"model_{model}", "plateau"):
            try:
                a = g[c].to_numpy(dtype=float)
            except (TypeError, ValueError):
                raise RunError(f"{path}: column '{c}' of joint '{joint}' is not numeric") from None
            bad = np.nonzero(~np.isfinite(a))[0]
            if bad.size:
                raise RunError(f"{path}: column '{c}' has a non-finite value for joint '{joint}' "
                               f"(row {int(g.index[bad[0]])}); expected finite numbers")
            cols[c] = a
        settling = None
        if "settling" in g.columns:
            col = g["settling"]
            if col.isna().any() or not all(isinstance(v, bool | np.bool_) for v in col.unique()):
                raise RunError(f"{path}: column 'settling' of joint '{joint}' must hold true/false values")
            settling = col.to_numpy(dtype=bool)
        out[str(joint)] = JointResiduals(str(joint), cols["t"], cols["dq"], cols["friction"] - cols[f"model_{model}"],
                                         cols["plateau"].astype(np.int64), cols["friction"], settling)
    return out
