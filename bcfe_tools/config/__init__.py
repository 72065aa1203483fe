"""bcfe's input files as typed, validated models (pydantic v2), with one validation mechanism.

- :mod:`.controller` — the controller config ``bcfe.toml``: :class:`ControllerConfig`,
  :class:`BoundTable`, :class:`NricGains`, :class:`JointGains`, :class:`TaskGains`; the
  ranges of its numeric keys in one block.
- :mod:`.controller_file` — :func:`load_config`, :func:`save_config`, :func:`default_config`.
- :mod:`.profile` — the plant profile (ground truth of the simulated robot): :func:`load_profile`.
- :mod:`._validation` — the shared base model and the one place that turns a pydantic
  ValidationError into ``<file>: key 'a.b': <what is wrong> (<what was expected>)``.

Docs: docs/config.md (``bcfe.toml``), docs/plant.md (profiles).
"""
from bcfe_tools.config.controller import (
    friction_model_names,
    SCHEMA_VERSION,
    BoundTable,
    ControllerConfig,
    FrictionParams,
    JointGains,
    NricGains,
    TaskGains,
    TemperatureCoeffs,
    evaluate_bounds,
)
from bcfe_tools.config.controller_file import (
    config_from_dict,
    config_to_dict,
    default_config,
    default_config_path,
    load_config,
    save_config,
)
from bcfe_tools.config.profile import Profile, bundled_profiles, load_profile

__all__ = [
    "BoundTable", "ControllerConfig", "friction_model_names", "FrictionParams", "JointGains", "NricGains", "Profile",
    "SCHEMA_VERSION", "TaskGains", "TemperatureCoeffs", "bundled_profiles", "config_from_dict", "config_to_dict", "default_config",
    "default_config_path", "evaluate_bounds", "load_config", "load_profile", "save_config",
]
