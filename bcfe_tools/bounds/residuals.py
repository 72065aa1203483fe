"""Read an identification run folder's residuals and fitted friction (docs/architecture.md).

``residuals.parquet``: one row per friction sample of the constant-velocity sweeps, columns
``joint`` (str), ``t`` [s], ``dq`` [rad/s], ``friction`` [N m], ``model_static`` [N m],
``model_lugre`` [N m], ``plateau`` (int), ``settling`` (bool). The residual of model m is
``friction − model_<m>``. ``identification.json``: ``{"robot", "seed", "joints": {joint:
{"static": {...}, "lugre": {...}, ...}}}``.
"""
from __future__ import annotations

import os
from pathlib import Path
from typing import NamedTuple

import numpy as np

from bcfe_tools.errors import RunError
from bcfe_tools.friction import MODELS as FRICTION_MODELS
from bcfe_tools.friction import LugreParams, StaticParams
from bcfe_tools.reading import load_json

MODELS = ("static", "lugre", "asymmetric")  # the models `bcfe identify` fits (asymmetric: with --asymmetric)
COLUMNS = ("joint", "t", "dq", "friction", "plateau")  # + model_<model>


class JointResiduals(NamedTuple):
    """Residual samples of one joint, in time order.

    Attributes:
        joint: joint name; t: time [s] (n,); dq: measured velocity [rad/s] (n,);
        r: residual friction − model [N m] (n,); plateau: plateau id (n,);
        friction: measured friction [N m] (n,) (None when only residuals are known).
    """

    joint: str
    t: np.ndarray
    dq: np.ndarray
    r: np.ndarray
    plateau: np.ndarray
    friction: np.ndarray | None = None


class Identification(NamedTuple):
    """What fit-bound needs from ``identification.json``.

    Attributes:
        robot: robot name or model path; seed: the sweep's seed (None for a log);
        params: joint -> {"static": StaticParams | None, "lugre": LugreParams | None};
        temperature: joint -> its ``temperature`` fit (a_coulomb, a_viscous [1/K], their
            standard errors and identified flags, t_ref [°C]) where the log spanned a range.
    """

    robot: str
    seed: int | None
    params: dict[str, dict[str, StaticParams | LugreParams | None]]
    temperature: dict[str, dict] = {}


def _params(path: Path, joint: str, model: str, d) -> StaticParams | LugreParams | None:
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


def read_identification(folder: str | os.PathLike) -> Identification:
    """Parse ``<folder>/identification.json``; RunError naming the file and key otherwise."""
    path = Path(folder) / "identification.json"
    if not path.is_file():
        raise RunError(f"{path}: not found (expected the output of `bcfe identify` in {folder})")
    doc = load_json(path, RunError, "the identification.json of `bcfe identify`")
    if not isinstance(doc, dict) or not isinstance(doc.get("joints"), dict) or not isinstance(doc.get("robot"), str):
        raise RunError(f"{path}: expected an object with 'robot' (string) and 'joints' (object)")
    params, temps = {}, {}
    for joint, d in doc["joints"].items():
        if not isinstance(d, dict):
            raise RunError(f"{path}: joints.{joint} must be an object")
        params[joint] = {m: _params(path, joint, m, d.get(m)) for m in MODELS}
        tf = d.get("temperature")
        if tf is not None:
            keys = ("a_coulomb", "a_viscous", "t_ref", "a_coulomb_identified", "a_viscous_identified")
            if not isinstance(tf, dict) or any(k not in tf for k in keys):
                raise RunError(f"{path}: joints.{joint}.temperature must hold {', '.join(keys)}")
            temps[joint] = tf
    seed = doc.get("seed")
    return Identification(doc["robot"], seed if isinstance(seed, int) else None, params, temps)


def read_residuals(folder: str | os.PathLike, model: str) -> dict[str, JointResiduals]:
    """Per-joint residuals of ``model`` (static | lugre | asymmetric) from ``<folder>/residuals.parquet``."""
    import pandas as pd

    if model not in MODELS:
        raise RunError(f"unknown model '{model}' (expected one of: {', '.join(MODELS)})")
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
        hint = " (run `bcfe identify --asymmetric` for --model asymmetric)" if model == "asymmetric" else ""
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
        out[str(joint)] = JointResiduals(str(joint), cols["t"], cols["dq"], cols["friction"] - cols[f"model_{model}"],
                                         cols["plateau"].astype(np.int64), cols["friction"])
    return out
