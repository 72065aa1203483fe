"""The result types of an identification (one joint's, a log's), apart from the pipelines
that make them (:mod:`.pipeline` for plateaus, :mod:`.trajectory` for any motion)."""
from __future__ import annotations

from dataclasses import dataclass, field

from bcfe_tools.identify.identifiability import ParameterReport
from bcfe_tools.identify.nlp import FitResult
from bcfe_tools.identify.samples import FrictionSamples, PlateauPoint
from bcfe_tools.identify.segments import Plateau, PlateauScan, Presliding


def _lugre_keys(steady: dict[str, float], presliding: dict[str, float]) -> dict[str, float]:
    """The six LuGre values in order, steady-state fit first, presliding fit on top."""
    merged = {**steady, **presliding}
    return {k: merged[k] for k in ("Fc", "Fs", "vs", "sigma0", "sigma1", "sigma2")}


@dataclass(frozen=True)
class JointIdentification:
    """Everything identified for one joint.

    Attributes:
        joint: name; samples: the joint's friction samples; plateaus / points: the detected
        plateaus and their mean friction; static, lugre_steady, presliding: fit results
        (presliding is None when the log has no presliding segment: then LuGre's σ0, σ1
        are unknown and only its steady state is reported); presliding_segments: the
        segments used for σ0, σ1; scan: every candidate plateau with its verdict;
        offset: the torque offset b [N m] removed before the LuGre fits (0 with one direction);
        parameters: model → parameter → :class:`ParameterReport`; warnings: for the user.
    """

    joint: str
    samples: FrictionSamples
    plateaus: list[Plateau]
    points: list[PlateauPoint]
    static: FitResult
    lugre_steady: FitResult
    presliding: FitResult | None
    presliding_segments: list[Presliding]
    scan: PlateauScan | None = None
    offset: float = 0.0
    parameters: dict[str, dict[str, ParameterReport]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    method: str = "plateaus"
    temperature: object | None = None  # :class:`.temperature.TemperatureFit` where temp_ spans a range
    asymmetric: FitResult | None = None  # per-direction static model (--asymmetric, :mod:`.asymmetric`)

    @property
    def lugre(self) -> dict[str, float] | None:
        """LuGre parameters Fc, Fs, vs, sigma0, sigma1, sigma2 (SI); None without presliding data."""
        return None if self.presliding is None else _lugre_keys(self.lugre_steady.params, self.presliding.params)

    @property
    def lugre_stderr(self) -> dict[str, float] | None:
        return None if self.presliding is None else _lugre_keys(self.lugre_steady.stderr, self.presliding.stderr)


@dataclass(frozen=True)
class Identification:
    """The result of identifying the joints of a log; timings [s] by stage.

    method: the method used; method_reason: why (auto mode's evidence, or the user's
    --method); still: logged joints that do not move (not identified; their logged state
    is in the rigid-body model of the others), when no joints were chosen."""

    robot: str
    joints: dict[str, JointIdentification]
    timings: dict[str, float] = field(default_factory=dict)
    method: str = "plateaus"
    inertial: object | None = None  # trajectory mode's InertialReport
    method_reason: str = ""
    still: tuple[str, ...] = ()
