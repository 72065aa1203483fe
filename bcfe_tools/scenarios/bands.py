"""The seeds' bands of the figures: the range over the plant seeds of one run's position
error and TCP position, from signals each worker decimates to :data:`BAND_SAMPLES`.
"""
from __future__ import annotations

#: Samples kept per seed for the figures' bands (the signals are decimated to at most this).
BAND_SAMPLES = 3000


def band(results: list):
    """(t, err_lo, err_hi, p_lo, p_hi) over the seeds of one run: min and max of the
    decimated position error [m] and TCP position [m] at each sample."""
    import numpy as np

    n = min(len(r.t_band) for r in results)
    err = np.array([r.err_band[:n] for r in results])
    p = np.array([r.p_band[:n] for r in results])
    return results[0].t_band[:n], err.min(axis=0), err.max(axis=0), p.min(axis=0), p.max(axis=0)
