"""How often the plateau rule (bcfe_tools/identify/segments.py) accepts what is not a plateau.

    python tools/plateau_false_accept.py [--trials 100]

A 2-s window at 0.3 rad/s between 0.1-s ramps from rest, with white velocity noise of 1, 10
and 50 % of the speed; the window is flat, a linear ramp (velocity changing by the given
fraction end to end) or a symmetric peak (bending by the given fraction between centre and
ends). A slow ramp is rightly cut into shorter pieces that are each constant within the
tolerance, so what counts is what the accepted plateaus contain: a *false accept* is an
accepted plateau over which the true velocity varies by more than 8 % of its speed (twice
the 4 % tolerance). Prints, per cell, the false accepts among the accepted plateaus and the
fraction of the window covered by accepted plateaus (the table in docs/your-robot-log.md).
"""
from __future__ import annotations

import argparse

import numpy as np

from bcfe_tools.identify.segments import scan_plateaus


def accept_rate(kind: str, size: float, noise_rel: float, trials: int, speed: float = 0.3,
                dur: float = 2.0, dt: float = 1e-3) -> tuple[float, float]:
    """(false accepts / accepted plateaus, mean fraction of the window covered) [-]."""
    t = np.arange(int(dur / dt)) * dt
    x = 2 * t / t[-1] - 1
    v = {"flat": np.full_like(t, speed), "ramp": speed * (1 + 0.5 * size * x),
         "peak": speed * (1 - size * x ** 2)}[kind]
    vv = np.concatenate([np.zeros(200), np.linspace(0, v[0], 100), v, np.linspace(v[-1], 0, 100), np.zeros(200)])
    tt = np.arange(vv.size) * dt
    q = np.cumsum(vv) * dt
    n_acc = n_false = 0
    cover = 0.0
    for seed in range(trials):
        dq = vv + np.random.default_rng(seed).normal(0, noise_rel * speed, vv.size)
        s = scan_plateaus(tt, q, dq)
        for p in s.plateaus:
            true = vv[p.steady:p.stop]
            n_acc += 1
            n_false += (true.max() - true.min()) > 0.08 * abs(true.mean())
        cover += sum(p.stop - p.steady for p in s.plateaus) / v.size
    return (n_false / n_acc if n_acc else 0.0), cover / trials


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=100)
    a = ap.parse_args()
    sizes = (0.04, 0.08, 0.16)
    print("| noise (std / speed) | flat | " + " | ".join(f"ramp {100 * s:.0f} %" for s in sizes) + " | "
          + " | ".join(f"peak {100 * s:.0f} %" for s in sizes) + " |")
    print("|---" * (2 + 2 * len(sizes)) + "|")
    for noise in (0.01, 0.1, 0.5):
        cells = [accept_rate("flat", 0, noise, a.trials)]
        cells += [accept_rate("ramp", s, noise, a.trials) for s in sizes]
        cells += [accept_rate("peak", s, noise, a.trials) for s in sizes]
        print(f"| {100 * noise:.0f} % | " + " | ".join(f"{100 * f:.1f} % ({100 * c:.0f} %)" for f, c in cells) + " |")


if __name__ == "__main__":
    main()
