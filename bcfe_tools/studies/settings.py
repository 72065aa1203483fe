"""What a study runs (:class:`StudySettings`, checked) and what it gives (:class:`Study`)."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from bcfe_tools.errors import RunError
from bcfe_tools.studies import candidates as cand
from bcfe_tools.studies.adapter import NOMINAL, StudyScenarios, Variation
from bcfe_tools.studies.objectives import MAX_RETURN_S
from bcfe_tools.studies.pareto import Choice

FAMILIES = ("alpha", "fitted", "scaled")
MAX_SEEDS = 100  # as `bcfe run --seeds`


@dataclass(frozen=True)
class StudySettings:
    """What to run. seeds: seeds 0..seeds-1; n_alpha: coarse α grid size; refine: rounds of
    refinement near the front; families: of :data:`FAMILIES`; fit_settings: (coverage,
    margin) pairs; scales: per-group scales; options: the scenarios; profile: plant profile
    (None: the config's robot's, as `bcfe run` chooses; :func:`~.tune.study_profile`);
    variations: the robustness conditions every candidate runs under (each at every seed;
    default the nominal plant only, see :func:`variation_grid`); max_return_s: the return
    requirement after the push [s] (:data:`MAX_RETURN_S`; inf: none)."""

    seeds: int = 3
    n_alpha: int = 8
    refine: int = 2
    families: tuple[str, ...] = FAMILIES
    fit_settings: tuple = cand.FIT_SETTINGS
    scales: tuple = cand.GROUP_SCALES
    options: StudyScenarios = field(default_factory=StudyScenarios)
    profile: str | None = None
    variations: tuple[Variation, ...] = (NOMINAL,)
    max_return_s: float = MAX_RETURN_S

    def check(self) -> None:
        if not self.max_return_s > 0:  # inf (no requirement) passes, nan does not
            raise RunError(f"--max-return-time must be a positive number of seconds or inf, got {self.max_return_s}")
        if not 1 <= self.seeds <= MAX_SEEDS:
            raise RunError(f"--seeds must be in 1 … {MAX_SEEDS} (as `bcfe run --seeds`), got {self.seeds}")
        if self.n_alpha < 2:
            raise RunError(f"--n-alpha must be >= 2, got {self.n_alpha}")
        if self.refine < 0:
            raise RunError(f"--refine must be >= 0, got {self.refine}")
        bad = [f for f in self.families if f not in FAMILIES]
        if bad:
            raise RunError(f"--families: unknown family '{bad[0]}' (expected some of: {', '.join(FAMILIES)})")
        if not self.variations or len(set(self.variations)) != len(self.variations):
            raise RunError("variations: expected at least one, each once")


@dataclass
class Study:
    """The outcome: one row per candidate (``table``, a DataFrame), the choice, where the
    outputs went, run counts (total, from the cache), whether seeds changed any result, and
    the α above which the constant bound never bound in the tracking scenario (``alpha_free`` [N m])."""

    table: object
    choice: Choice
    out: Path
    n_runs: int
    n_cached: int
    seeds_vary: bool
    alpha_free: float
    settings: StudySettings
    source: Path
    notes: tuple[str, ...] = ()  # e.g. cache entries discarded as corrupt
