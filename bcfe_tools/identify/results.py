"""The result types of an identification (one joint's, a log's), apart from the pipelines
that make them (:mod:`.pipeline` for plateaus, :mod:`.trajectory` for any motion)."""
from __future__ import annotations

from dataclasses import dataclass, field

from bcfe_tools.identify.identifiability import ParameterReport
from bcfe_tools.identify.nlp import FitResult
from bcfe_tools.identify.samples import FrictionSamples, PlateauPoint
from bcfe_tools.identify.segments import Plateau, PlateauScan, Presliding


@dataclass(frozen=True)
class JointIdentification:
    """Everything identified for one joint.

    Attributes:
        joint: name; samples: the joint's friction samples; plateaus / points: the detected
        plateaus and their mean friction; fits: friction model name (a key of
        :data:`bcfe_tools.friction.MODELS`) → its steady-state fit (``static`` first: its
        torque offset is removed before the others; ``asymmetric`` with --asymmetric);
        presliding: the presliding fit of a model's dynamic parameters (LuGre's σ0, σ1; None
        when the log has no presliding segment: then only LuGre's steady state is reported);
        presliding_segments: the segments used for σ0, σ1; scan: every candidate plateau with
        its verdict; offset: the torque offset b [N m] removed before the other fits (0 with
        one direction); parameters: model → parameter → :class:`ParameterReport`;
        warnings: for the user; pose_bias: how far the sweep pose (load, one position) may
        bias Fc and Fs (:class:`.pose_bias.PoseBias`, plateau method; None otherwise).
    """

    joint: str
    samples: FrictionSamples
    plateaus: list[Plateau]
    points: list[PlateauPoint]
    fits: dict[str, FitResult]
    presliding: FitResult | None
    presliding_segments: list[Presliding]
    scan: PlateauScan | None = None
    offset: float = 0.0
    parameters: dict[str, dict[str, ParameterReport]] = field(default_factory=dict)
    warnings: tuple[str, ...] = ()
    method: str = "plateaus"
    temperature: object | None = None  # :class:`.temperature.TemperatureFit` where temp_ spans a range
    pose_bias: object | None = None  # :class:`.pose_bias.PoseBias` (plateau method)

    @property
    def static(self) -> FitResult:
        """The paper's static model's fit (with the torque offset)."""
        return self.fits["static"]

    @property
    def lugre_steady(self) -> FitResult:
        """LuGre's steady-state fit (Fc, Fs, vs, sigma2)."""
        return self.fits["lugre"]

    @property
    def asymmetric(self) -> FitResult | None:
        """The per-direction static model's fit (--asymmetric), else None."""
        return self.fits.get("asymmetric")

    def complete(self, model: str) -> bool:
        """True when the steady-state fit of ``model`` determines all its parameters."""
        return set(self.fits[model].params) >= set(self.fits[model].friction_model.names)

    def _merged(self, model: str, what: str) -> dict[str, float] | None:
        fit = self.fits[model]
        names = fit.friction_model.names
        if self.complete(model):
            return {k: getattr(fit, what)[k] for k in names}
        pre = self.presliding
        if pre is None or pre.model != model:
            return None
        merged = {**getattr(fit, what), **getattr(pre, what)}
        return {k: merged[k] for k in names}

    def model_params(self, model: str) -> dict[str, float] | None:
        """Every parameter of ``model`` in its order (SI): the steady-state fit, with the
        presliding fit's where the steady state leaves some out (LuGre's σ0, σ1); None when
        those are unknown (no presliding data)."""
        return self._merged(model, "params")

    def model_stderr(self, model: str) -> dict[str, float] | None:
        """The standard errors of :meth:`model_params`."""
        return self._merged(model, "stderr")

    @property
    def lugre(self) -> dict[str, float] | None:
        """LuGre parameters Fc, Fs, vs, sigma0, sigma1, sigma2 (SI); None without presliding data."""
        return self.model_params("lugre")

    @property
    def lugre_stderr(self) -> dict[str, float] | None:
        return self.model_stderr("lugre")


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
