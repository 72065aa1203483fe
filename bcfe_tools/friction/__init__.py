"""Friction laws the toolkit fits and feeds forward, on numpy arrays and on casadi symbols.

- :mod:`.static` — the paper's Coulomb + exponential-viscous model (Section IV).
- :mod:`.lugre` — LuGre (Canudas de Wit et al. 1995): Stribeck steady state and bristle ODE.

Each law is a pure function of velocity (and state, for LuGre) and parameters, written once
for both backends, so fitting, residuals, plots and the controller's feed-forward share it.
"""
from bcfe_tools.friction.lugre import LugreParams, lugre_steady_state, lugre_z_step, stribeck_g
from bcfe_tools.friction.static import StaticParams, static_friction

__all__ = [
    "LugreParams",
    "StaticParams",
    "lugre_steady_state",
    "lugre_z_step",
    "static_friction",
    "stribeck_g",
]
