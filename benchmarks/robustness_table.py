"""Robustness table of docs/scenarios.md: Exp1 RMS error and Exp2 peak plate force for nric,
bounded α = 15 and the config's fitted f(q̇), over an unmodelled payload, a plant friction
scale and a controller model (link mass) error, each varied alone, with 95 % intervals over
the plant seeds (medians [low, high]; `bcfe run`'s statistics). Prints a markdown table.

    python benchmarks/robustness_table.py --config runs/<stamp>/fit-bound/bcfe.toml \
        [--seeds 5] [--duration 12] [--workers 2]

Every cell is one `run_experiments` call (the library behind `bcfe run --payload KG
--friction-scale S --model-error F`), the runs shortened to ``--duration`` seconds (12 s
covers Exp1's first two edges and Exp2's plate contact at the default speed).
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from bcfe_tools.scenarios.runner import run_experiments
from bcfe_tools.scenarios.trace import bounded_run, fitted_run, ideal_run, nric_run

SETTINGS = [("nominal", {}),
            ("payload 3.5 kg", {"payload_kg": 3.5}), ("payload 7 kg", {"payload_kg": 7.0}),
            ("friction x0.7", {"friction_scale": 0.7}), ("friction x1.5", {"friction_scale": 1.5}),
            ("model error +10 %", {"model_error": 0.1}), ("model error +20 %", {"model_error": 0.2})]
RUNS = ("nric", "bounded-a15", "bounded-fitted")


def _fmt(e: dict, key: str, scale: float) -> str:
    v, ci = e.get(key), e.get(f"{key}_ci")
    if v is None:
        return "–"
    return f"{v * scale:.3g} [{ci[0] * scale:.3g}, {ci[1] * scale:.3g}]" if ci else f"{v * scale:.3g}"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None)
    ap.add_argument("--seeds", type=int, default=5)
    ap.add_argument("--duration", type=float, default=12.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    runs = []
    for sc in ("exp1", "exp2"):
        runs += [ideal_run(sc), nric_run(sc), bounded_run(sc, 15.0), fitted_run(sc)]
    rows = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        for k, (label, opts) in enumerate(SETTINGS):
            out = run_experiments(runs, config=args.config, out=Path(tmp) / f"s{k}", duration=args.duration,
                                  workers=args.workers, seeds=args.seeds, save_traces=False, **opts)
            by = {(e["scenario"], e["run"]): e for e in out.entries}
            cells = [_fmt(by[("exp1", r)], "rms_position_error_m", 1e3) for r in RUNS]
            cells += [_fmt(by[("exp2", r)], "peak_plate_force_n", 1.0) for r in RUNS]
            faults = sum(e["fault_ticks"] for e in out.entries)
            rows.append(f"| {label} | " + " | ".join(cells) + f" | {faults} |")
            print(rows[-1], flush=True)
    print()
    print(f"{args.seeds} seeds, runs of {args.duration:g} s, config {args.config or 'bundled defaults'}; "
          f"wall {time.perf_counter() - t0:.0f} s")
    print("| setting | Exp1 RMS nric [mm] | Exp1 RMS α=15 [mm] | Exp1 RMS fitted [mm] "
          "| Exp2 peak plate nric [N] | α=15 [N] | fitted [N] | fault ticks |")
    print("|---|---|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
