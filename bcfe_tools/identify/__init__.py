"""Friction identification: sweeps, the log format, segment detection, friction samples and
casadi/IPOPT fits of the paper's static model and LuGre (docs/identify.md).

- :mod:`.log` — the log format (read with validation, write); docs/log-format.md.
- :mod:`.design`, :mod:`.sweep` — the sweep protocol on the simulated robot.
- :mod:`.samples`, :mod:`.segments` — friction samples τ − RNEA, plateaus, presliding.
- :mod:`.nlp`, :mod:`.fit_steady`, :mod:`.fit_presliding` — the fits.
- :mod:`.pipeline` — log → :class:`~.pipeline.Identification`; :mod:`.outputs`, :mod:`.plot`.
- :mod:`.stage` — `bcfe identify` as one call: :func:`~.stage.run_identification` →
  :class:`~.stage.IdentifyResult` (sweep or log, fits, provenance, outputs, notices).
"""
from bcfe_tools.identify.log import JointLog, Log, read_log, write_log
from bcfe_tools.identify.pipeline import Identification, JointIdentification, identify_log

__all__ = ["Identification", "JointIdentification", "JointLog", "Log", "identify_log", "read_log", "write_log"]
