"""The ranges of `bcfe run`'s seed count and robustness variations, checked before any run."""
from __future__ import annotations

from bcfe_tools.errors import RunError


def check_robustness(seeds: int, payload_kg: float, friction_scale: float, model_error: float) -> None:
    """The ranges `bcfe run` accepts for --seeds (1 … 100) and the robustness variations
    (payload [kg], friction scale [-], model error [-]); RunError naming the option otherwise.
    Shared with `bcfe tune` (:mod:`bcfe_tools.studies.tune`)."""
    import math

    if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= 100:
        raise RunError(f"--seeds must be a whole number in 1 … 100, got {seeds!r}")
    if not (math.isfinite(payload_kg) and 0.0 <= payload_kg <= 50.0):
        raise RunError(f"--payload must be in 0 … 50 kg, got {payload_kg}")
    if not (math.isfinite(friction_scale) and 0.0 < friction_scale <= 10.0):
        raise RunError(f"--friction-scale must be in (0, 10], got {friction_scale}")
    if not (math.isfinite(model_error) and -0.9 <= model_error <= 1.0):
        raise RunError(f"--model-error must be in -0.9 … 1 (a fraction of the link masses), got {model_error}")
