"""What the bound table does near rest, where the feed-forward's smoothed sign withholds
Coulomb friction (``bcfe fit-bound --deficit``; docs/bounds.md, "Near rest").

- ``compensate``: the table also covers the sign deficit (1 − tanh(|q̇|/w))·|τ_model| and
  the breakaway floor margin·(Fs − |τ̂_f|) (:func:`~bcfe_tools.bounds.demand.controller_bound`),
  so the real plant gets them from the compensation;
- ``nominal``: the table is the fitted bound on the model's misfit alone; near rest the
  λ law of eq. (10) sends what exceeds it — the withheld Coulomb friction — to the nominal
  plant, which then follows the real one through reversals and after a push.

Only constants: the command line reads them without importing the fit.
"""
COMPENSATE, NOMINAL = "compensate", "nominal"
DEFICITS = (NOMINAL, COMPENSATE)
DEFAULT_DEFICIT = NOMINAL
