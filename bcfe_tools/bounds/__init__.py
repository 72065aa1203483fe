"""Compensation bounds f_i(q̇) from identification residuals, and the controller config.

- :mod:`.config` — ``bcfe.toml``: :class:`~.config.ControllerConfig`, :class:`~.config.BoundTable`,
  gains, ``load_config`` / ``save_config`` / ``default_config`` (validates every key).
- :mod:`.quantile` — distribution-free upper confidence bounds on a coverage quantile.
- :mod:`.fit` — per-joint velocity-dependent bound from a residual table (issue 4 §2).
- :mod:`.report` — per-bin coverage tables and the per-joint plots.

Import the submodules directly; this package imports nothing heavy on its own.
"""
