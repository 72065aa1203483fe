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


def register(model: FrictionModel) -> FrictionModel:
    """Add ``model`` to :data:`MODELS` (a model module outside bcfe calls it on its ``MODEL``);
    TypeError when its name or kernel code is taken, or it has no ``kernel``."""
    if model.name in MODELS and MODELS[model.name] is not model:
        raise TypeError(f"friction model '{model.name}' is registered already")
    taken = {m.kernel_code: m.name for m in MODELS.values() if m is not model}
    if model.kernel_code in taken or model.kernel_code <= 0:
        raise TypeError(f"{model.name}: kernel code {model.kernel_code} is taken ({taken.get(model.kernel_code, 'none')}"
                        f"); the next free one is {max(taken, default=0) + 1}")
    if model.kernel is None:
        raise TypeError(f"{model.name}: no kernel(p, v, s) for the tick")
    MODELS[model.name] = model
    return model


def unregister(name: str) -> None:
    """Remove the model ``name`` from :data:`MODELS` (tests that register their own)."""
    from bcfe_tools.friction.base import MODELS_BY_PARAMS

    model = MODELS.pop(name, None)
    if model is not None and MODELS_BY_PARAMS.get(model.params_type) is model:
        del MODELS_BY_PARAMS[model.params_type]


ENTRY_POINTS = "bcfe.friction_models"  # entry-point group of friction models installed with another package


def load_installed() -> list[str]:
    """Register the friction models other installed packages declare in their metadata,
    ``[project.entry-points."bcfe.friction_models"] <name> = "<module>:MODEL"``, so every bcfe
    process (the CLI, parallel workers) knows them; returns their names. A model module that
    does not load, or whose entry is no FrictionModel, is refused with one TypeError naming it."""
    from importlib.metadata import entry_points

    names = []
    for ep in entry_points(group=ENTRY_POINTS):
        try:
            model = ep.load()
        except Exception as exc:  # the other package's import error, with its own message
            raise TypeError(f"friction model entry point '{ep.name}' ({ep.value}) does not load: {exc}") from None
        if not isinstance(model, FrictionModel):
            raise TypeError(f"friction model entry point '{ep.name}' ({ep.value}) is a {type(model).__name__}, "
                            "expected a bcfe_tools.friction.FrictionModel")
        names.append(register(model).name)
    return names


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
    "load_installed",
    "register",
    "unregister",
    "static_friction",
    "stribeck_g",
]

load_installed()
