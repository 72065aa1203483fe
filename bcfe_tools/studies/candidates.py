"""Families of compensation bounds derived from one identification, each a full bcfe.toml.

- ``alpha``: the paper's constant bound f_i = α·w_i (Sec. V, w = 1, 1, 1, .5, .5, .5) on a grid
  of α from 0 to past the point where the bound stops binding (the controller then equals
  unbounded NRIC, eq. (3) with λ = 1 in eq. (10)).
- ``fitted``: the velocity-dependent f_i(|q̇|) of `bcfe fit-bound` (:func:`bcfe_tools.bounds.
  pipeline.fit_bounds`) at several (coverage, margin) settings.
- ``scaled``: one fitted f_i(|q̇|) scaled per joint group (base joints, wrist joints).
- ``nric``: the unbounded compensator, the reference the α grid converges to (not choosable:
  it has no bound to write).

Every candidate carries the same gains, limits and feed-forward (those of the fit-bound config).
"""
from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from bcfe_tools.bounds.fit import paper_constant_bounds
from bcfe_tools.config.controller import PAPER_WEIGHTS
from bcfe_tools.config import BoundTable, ControllerConfig

#: (coverage, margin) of the fitted family; (0.99, 1.2) is `bcfe fit-bound`'s default.
FIT_SETTINGS = ((0.95, 1.0), (0.99, 1.0), (0.99, 1.2), (0.999, 1.5))
#: Scales of the ``scaled`` family, applied to base and wrist joints independently.
GROUP_SCALES = (0.5, 1.0, 2.0)


@dataclass(frozen=True)
class Candidate:
    """One point of the study: a name, its family and parameters, the config and the mode."""

    name: str
    family: str
    config: ControllerConfig = field(repr=False)
    mode: str = "bounded"
    alpha: float | None = None
    coverage: float | None = None
    margin: float | None = None
    scale_base: float | None = None
    scale_wrist: float | None = None

    @property
    def toml(self) -> str:
        """The config as TOML text (what workers receive and the cache hashes)."""
        return config_text(self.config)

    def params(self) -> dict:
        """The family parameters (None where not applicable)."""
        return {"alpha": self.alpha, "coverage": self.coverage, "margin": self.margin,
                "scale_base": self.scale_base, "scale_wrist": self.scale_wrist}


def config_text(cfg: ControllerConfig) -> str:
    """``cfg`` as TOML text."""
    import tomli_w

    from bcfe_tools.config import config_to_dict

    return tomli_w.dumps(config_to_dict(cfg))


def alpha_name(alpha: float) -> str:
    """``a15``, ``a7.5``: the name of a constant-bound candidate."""
    return f"a{alpha:g}"


def alpha_candidate(base: ControllerConfig, alpha: float, weights=PAPER_WEIGHTS) -> Candidate:
    """The paper's constant bound α·w on ``base``'s gains and feed-forward."""
    bound = paper_constant_bounds(float(alpha), tuple(weights), base.joint_names)
    prov = dict(base.provenance, kind="constant", alpha=float(alpha), weights=",".join(f"{w:g}" for w in weights))
    return Candidate(alpha_name(alpha), "alpha", base.replace(bound=bound, provenance=prov), alpha=float(alpha))


#: The paper's α [N m], always part of the grid.
PAPER_ALPHA = 15.0


def alpha_grid(alpha_free: float, n: int = 8, marked=(5.0, 10.0, 30.0), past: float = 1.25) -> list[float]:
    """α values [N m]: ``n`` evenly spaced on [0, past·alpha_free], the ``marked`` ones below
    that end and the paper's 15, rounded to 0.1 N m. ``alpha_free``: the α above which the
    bound never binds."""
    top = past * max(float(alpha_free), 1.0)
    vals = set(np.round(np.linspace(0.0, top, n), 1).tolist()) | {float(a) for a in marked if a <= top}
    return sorted(vals | {PAPER_ALPHA})


def nric_candidate(base: ControllerConfig) -> Candidate:
    """Unbounded NRIC on ``base`` (mode nric: the bound is not used)."""
    return Candidate("nric", "nric", base, mode="nric")


def fitted_candidates(identify: str | os.PathLike, gains: str | os.PathLike, model: str = "static",
                      settings=FIT_SETTINGS) -> list[Candidate]:
    """f_i(|q̇|) fitted by `bcfe fit-bound`'s library call at each (coverage, margin) of ``settings``,
    from the identify folder ``identify`` with the gains of the config file ``gains``."""
    from bcfe_tools.bounds.pipeline import fit_bounds

    out = []
    with tempfile.TemporaryDirectory(prefix="bcfe-tune-fit-") as tmp:
        for cov, mar in settings:
            name = f"fit-c{cov:g}-m{mar:g}"
            res = fit_bounds(identify, model=model, coverage=cov, margin=mar, gains=gains,
                             out=Path(tmp) / name, plots=False)
            out.append(Candidate(name, "fitted", res.config, coverage=cov, margin=mar))
    return out


def joint_groups(cfg: ControllerConfig) -> tuple[tuple[str, ...], tuple[str, ...]]:
    """(base joints, wrist joints): the first three and the rest (a 6-joint arm's split)."""
    names = cfg.joint_names
    k = min(3, len(names))
    return names[:k], names[k:]


def scaled_candidate(fitted: Candidate, scale_base: float, scale_wrist: float) -> Candidate:
    """``fitted``'s f_i(|q̇|) times ``scale_base`` on the base joints and ``scale_wrist`` on the wrist."""
    cfg = fitted.config
    base, _ = joint_groups(cfg)
    bound = {j: BoundTable(t.velocity, t.value * (scale_base if j in base else scale_wrist))
             for j, t in cfg.bound.items()}
    prov = dict(cfg.provenance, scale_base=float(scale_base), scale_wrist=float(scale_wrist))
    return Candidate(f"{fitted.name}-b{scale_base:g}-w{scale_wrist:g}", "scaled",
                     cfg.replace(bound=bound, provenance=prov), coverage=fitted.coverage, margin=fitted.margin,
                     scale_base=float(scale_base), scale_wrist=float(scale_wrist))


def scaled_candidates(fitted: Candidate, scales=GROUP_SCALES) -> list[Candidate]:
    """Every (base, wrist) pair of ``scales`` except (1, 1), which is ``fitted`` itself."""
    return [scaled_candidate(fitted, b, w) for b in scales for w in scales if (b, w) != (1.0, 1.0)]
