"""How far the pose a joint was swept in may bias its Coulomb level (docs/identify.md, pose bias flag).

A reducer's Coulomb level grows with the load it transmits (Fc' = Fc + k |τ_L|) and varies
with the output position (ripple r(q)); the plateau fits take both as Coulomb friction. About
one sweep pose, with the other joints held, |τ_L| ≈ |g_k(q_k)| = a |sin(q_k + ψ)| is a first
harmonic of q_k — the same column as the ripple's first harmonic — so neither can be fitted
out of those data. :func:`pose_bias` states the bias instead, from the data alone (the link-side
load τ − friction = the rigid-body model's torque, the plateaus' positions) and typical
harmonic-drive values.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

#: Load-dependent Coulomb friction of a harmonic drive, as a share of the transmitted load torque
#: (a typical value, the one `bcfe init-robot`'s generic profile also uses; the models have no such
#: term): the scale of the load part of :func:`pose_bias`.
TYPICAL_LOAD_COEFF = 0.02
#: Position ripple of a harmonic drive's Coulomb level, first + second harmonic amplitude per
#: output revolution (typical: 3 % + 1.5 %, as in the generic profile): a joint swept about one
#: position measures the level *there*, off its mean over a revolution by up to this share.
TYPICAL_RIPPLE = 0.045
#: Plateaus whose positions spread less than this [rad] ran about one position: the default
#: sweep's centres are 2π/3 apart (:class:`.design.SweepDesign` ``centres``), which averages the
#: ripple's first two harmonics; one centre does not.
ONE_POSITION_SPREAD = 2 * np.pi / 3
#: Flag a joint whose Coulomb level may be biased by more than this share (the Fc target).
LOAD_BIAS_SHARE = 0.05


@dataclass(frozen=True)
class PoseBias:
    """How far the pose a joint was swept in may bias its Coulomb level Fc (and Fs).

    Attributes:
        load: mean link-side load |τ_L| = |τ − friction| over the plateaus [N m] (the rigid-body
            model's gravity and inertia torque); load_min, load_max: of the plateau means [N m].
        fc: the LuGre (steady-state) Coulomb level it is compared with [N m].
        load_bias: :data:`TYPICAL_LOAD_COEFF` × load / fc [-]: what a typical load-dependent
            Coulomb term adds to the fitted Fc.
        one_position: the plateaus spread less than :data:`ONE_POSITION_SPREAD` (spread [rad]),
            so the reducer's position ripple is not averaged.
        bound: load_bias + (:data:`TYPICAL_RIPPLE` if one_position) [-]: the bias "up to".
        flagged: bound > :data:`LOAD_BIAS_SHARE`.
    """

    load: float
    load_min: float
    load_max: float
    fc: float
    load_bias: float
    one_position: bool
    spread: float
    bound: float
    flagged: bool

    def as_dict(self) -> dict:
        return {**asdict(self), "parameters": ["Fc", "Fs"] if self.flagged else [],
                "assumed": {"load_coeff": TYPICAL_LOAD_COEFF, "ripple": TYPICAL_RIPPLE}}


def pose_bias(ji, log) -> PoseBias | None:
    """The pose bias of a plateau-method joint (a :class:`.results.JointIdentification` and its
    :class:`.log.Log`), from the data alone: τ_L = τ − friction (the rigid-body model's torque)
    on the plateaus' steady parts and the plateaus' mean positions. None without plateaus, a
    positive Fc or the joint's torque column."""
    s = ji.samples
    tau = log.joints[ji.joint].tau
    fit = ji.fits.get("lugre") or ji.static
    fc = float(fit.params.get("Fc", 0.0))
    if not ji.plateaus or not fc > 0.0 or tau.shape != s.friction.shape:
        return None
    loads = np.array([np.mean(np.abs(tau[p.steady:p.stop] - s.friction[p.steady:p.stop])) for p in ji.plateaus])
    where = np.array([np.mean(s.q[p.steady:p.stop]) for p in ji.plateaus])
    spread = float(where.max() - where.min())
    one = spread < ONE_POSITION_SPREAD
    load = float(np.mean(loads))
    lb = TYPICAL_LOAD_COEFF * load / fc
    bound = lb + (TYPICAL_RIPPLE if one else 0.0)
    return PoseBias(load=load, load_min=float(loads.min()), load_max=float(loads.max()), fc=fc, load_bias=lb,
                    one_position=bool(one), spread=spread, bound=bound, flagged=bool(bound > LOAD_BIAS_SHARE))
