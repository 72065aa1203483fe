"""Cost of evaluating the compensation bounds in a 1–4 kHz loop (figures, no assertions).

    python benchmarks/bench_bounds.py

Times, per call, ``evaluate_bounds`` over the six Indy7 joints with a preallocated output,
for the bundled constant table and for fitted-size tables (10 breakpoints), against a
baseline measured in the same run: one 6-vector numpy op (``np.multiply(a, b, out=c)``).
"""
from __future__ import annotations

import timeit

import numpy as np

from bcfe_tools.config import BoundTable, default_config, evaluate_bounds


def per_call(fn, number: int = 20000) -> float:
    return min(timeit.repeat(fn, number=number, repeat=5)) / number


def main() -> None:
    cfg = default_config("indy7")
    dq = np.abs(np.random.default_rng(0).normal(scale=0.3, size=6))
    out = np.empty(6)
    a, b, c = np.ones(6), np.ones(6), np.empty(6)
    base = per_call(lambda: np.multiply(a, b, out=c))
    const = cfg.bound_tables()
    fitted = tuple(BoundTable(np.geomspace(1e-3, 2.0, 10), np.linspace(20.0, 2.0, 10)) for _ in range(6))
    t_const = per_call(lambda: evaluate_bounds(const, dq, out))
    t_fit = per_call(lambda: evaluate_bounds(fitted, dq, out))
    print(f"baseline 6-vector numpy op:                 {base * 1e6:6.2f} µs")
    print(f"evaluate_bounds, 6 constant tables:         {t_const * 1e6:6.2f} µs  ({t_const / base:.1f}× baseline)")
    print(f"evaluate_bounds, 6 tables of 10 breakpoints: {t_fit * 1e6:6.2f} µs  ({t_fit / base:.1f}× baseline)")
    print(f"share of a 1 ms (1 kHz) / 0.25 ms (4 kHz) tick: {t_fit / 1e-3:.1%} / {t_fit / 2.5e-4:.1%}")


if __name__ == "__main__":
    main()
