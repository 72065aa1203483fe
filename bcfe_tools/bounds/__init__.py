"""Compensation bounds f_i(|q̇|) from identification residuals (the tables go into the
controller config, :mod:`bcfe_tools.config`).

- :mod:`.quantile` — distribution-free confidence bounds on a coverage quantile, with an
  effective sample size for autocorrelated samples.
- :mod:`.fit` — per-joint velocity-dependent bound from a residual table, and
  the comparison with constant bounds.
- :mod:`.demand` — what the compensation must supply; :mod:`.noise` — the torque reading's
  white noise averaged out of it; :mod:`.near_rest` — the table's near-rest mode;
  :mod:`.pose` — the term for loads and positions the one-pose sweep does not visit.
- :mod:`.residuals` — reading an identify folder; :mod:`.holdout` — coverage on another run;
  :mod:`.report` — per-bin coverage rows and plots; :mod:`.pipeline` — `bcfe fit-bound`.
- :mod:`.synthetic` — seeded synthetic residual tables for tests and examples.

Import the submodules directly; this package imports nothing heavy on its own.
"""
