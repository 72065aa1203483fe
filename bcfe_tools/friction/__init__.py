"""Friction models: one module per model, one protocol (:mod:`.base`), one registry.

- :mod:`.static` — the paper's Coulomb + exponential-viscous model (Section IV).
- :mod:`.lugre` — LuGre (Canudas de Wit et al. 1995): Stribeck steady state and bristle ODE.
- :mod:`.asymmetric` — the static model with per-direction parameters.

Each model's steady-state law is written once for numpy and casadi, so fitting, residuals,
plots, the config and the controller's feed-forward share it; :mod:`.kernel` is the tick's
(numba) form of the same laws. ``MODELS`` (name → model) is what the rest of bcfe reads.
Adding a model: docs/architecture.md, "How to add a friction model".
"""
from bcfe_tools.friction import asymmetric, lugre, static
from bcfe_tools.friction.asymmetric import AsymmetricParams
from bcfe_tools.friction.base import N_KERNEL_PARAMS, FrictionModel, Parameter, Params
from bcfe_tools.friction.lugre import LugreParams, bristle_step, lugre_steady_state, lugre_z_step, stribeck_g
from bcfe_tools.friction.static import StaticParams, static_friction

MODELS: dict[str, FrictionModel] = {m.name: m for m in (static.MODEL, lugre.MODEL, asymmetric.MODEL)}


def model_of(params: Params) -> FrictionModel:
    """The model of a parameter object (``StaticParams`` -> ``MODELS["static"]``, ...)."""
    return params.model


__all__ = [
    "MODELS",
    "N_KERNEL_PARAMS",
    "AsymmetricParams",
    "FrictionModel",
    "LugreParams",
    "Parameter",
    "Params",
    "StaticParams",
    "bristle_step",
    "lugre_steady_state",
    "lugre_z_step",
    "model_of",
    "static_friction",
    "stribeck_g",
]
