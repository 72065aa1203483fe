"""Exp1's α trend under ablations: which part of the plant or the controller makes a smaller
constant bound α·w track *better* (the paper reports the opposite: tracking improves as α
grows, up to NRIC) when the feed-forward is a fitted one.

For each variant, Exp1 (the full rectangle unless --duration) on the default Indy7 plant at
the config's rate, for the runs none/ff, α ∈ --alpha and nric, the RMS TCP error against the
ideal motion (the metric of `bcfe run`) and against the desired path, medians over --seeds:

    python -W ignore benchmarks/exp1_alpha_trend.py --config runs/<stamp>/fit-bound/bcfe.toml \\
        [--variant default --variant no-drive-noise ...] [--seeds 1] [--duration 16] [--workers 2]

Variants (each changes one thing against `default`): ``bundled-ff`` (the bundled config's
feed-forward, identified on a real Indy7, instead of --config's), ``no-drive-noise`` (the
drive's current-loop ripple off), ``no-sensor-noise`` (encoder jitter off), ``no-effects``
(ripple, load-dependent Coulomb and thermal drift off), ``width-0.002`` (the feed-forward's
sign width 0.002 rad/s instead of 0.01), ``ff-measured`` / ``ff-reference`` (the
feed-forward at the measured / reference velocity instead of the nominal one), ``no-integral``
(the NRIC integral gain KI = 0), ``gains-x0.5`` (the NRIC gain K halved).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from bcfe_tools.config import default_config, load_config
from bcfe_tools.plant import load_profile
from bcfe_tools.robot import load_robot
from bcfe_tools.scenarios.registry import build_scenario
from bcfe_tools.scenarios.report import run_metrics
from bcfe_tools.scenarios.simulate import simulate
from bcfe_tools.scenarios.trace import bounded_run, ff_run, ideal_run, nric_run

VARIANTS = ("default", "bundled-ff", "no-drive-noise", "no-sensor-noise", "no-effects", "width-0.002",
            "ff-measured", "ff-reference", "no-integral", "gains-x0.5")
_IDEAL: dict = {}


def _setup(config, variant: str):
    """(cfg, profile, simulate options) of a variant."""
    cfg = default_config("indy7") if config is None else load_config(config)
    prof = load_profile("indy7_default")
    opts = {}
    if variant == "bundled-ff":
        cfg = cfg.replace(friction=dict(default_config("indy7").friction))
    elif variant == "no-drive-noise":
        prof = prof.with_drive(torque_noise=0.0)
    elif variant == "no-sensor-noise":
        prof = prof.with_sensors(encoder_noise=0.0)
    elif variant == "no-effects":
        prof = prof.with_effects(load_dependent_coulomb=False, ripple=False, thermal=False)
    elif variant == "width-0.002":
        opts["sign_width"] = 0.002
    elif variant == "ff-measured":
        opts["ff_velocity"] = "measured"
    elif variant == "ff-reference":
        opts["ff_velocity"] = "reference"
    elif variant in ("no-integral", "gains-x0.5"):
        n = cfg.nric
        field = {"KI": np.zeros_like(np.asarray(n.KI))} if variant == "no-integral" else {"K": 0.5 * np.asarray(n.K)}
        cfg = cfg.replace(nric=n.model_copy(update=field))
    elif variant != "default":
        raise SystemExit(f"unknown variant {variant} (expected one of {', '.join(VARIANTS)})")
    return cfg, prof, opts


def job(item) -> dict:
    """One (config, variant, run name, α, seed, duration) Exp1 simulation → its errors [mm]."""
    config, variant, name, alpha, seed, duration = item
    robot = load_robot("indy7")
    cfg, prof, opts = _setup(config, variant)
    sc = build_scenario("exp1", robot, **({} if duration is None else {"duration": duration}))
    if (config, duration) not in _IDEAL:  # no friction, no compensation: the same for every variant
        _IDEAL[(config, duration)] = simulate(ideal_run("exp1"), sc, robot, cfg, prof, 0)
    ideal = _IDEAL[(config, duration)]
    spec = {"ff": lambda: ff_run("exp1"), "nric": lambda: nric_run("exp1")}.get(name, lambda: bounded_run("exp1", alpha))()
    tr = simulate(spec, sc, robot, cfg, prof, seed, **opts)
    m = run_metrics(sc, tr, ideal)
    to_path = np.sqrt(np.mean(np.sum((tr.p - tr.p_des) ** 2, axis=1)))
    return {"ideal": m["rms_position_error_m"] * 1e3, "path": float(to_path) * 1e3}


def main() -> None:
    from bcfe_tools.parallel import parallel_map

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default=None, help="bcfe.toml with the fitted feed-forward (default: bundled)")
    ap.add_argument("--variant", action="append", choices=VARIANTS)
    ap.add_argument("--alpha", action="append", type=float, help="constant bounds α [N m] (default 5, 15, 30)")
    ap.add_argument("--seeds", type=int, default=1)
    ap.add_argument("--duration", type=float, default=None, help="Exp1 length [s] (default: the full rectangle)")
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    variants = args.variant or list(VARIANTS)
    alphas = args.alpha or [5.0, 15.0, 30.0]
    runs = [("ff", 0.0)] + [(f"a{a:g}", a) for a in alphas] + [("nric", 0.0)]
    items = [(args.config, v, n, a, s, args.duration) for v in variants for n, a in runs for s in range(args.seeds)]
    t0 = time.perf_counter()
    out = parallel_map(job, items, workers=args.workers, label="run")
    head = " | ".join(n for n, _ in runs)
    print(f"| variant | {head} | trend (α↑ tracks better) |")
    print("|---|" + "---|" * len(runs) + "---|")
    k = 0
    for v in variants:
        cells, med = [], []
        for _ in runs:
            res = out[k:k + args.seeds]
            k += args.seeds
            mi, mp = np.median([r["ideal"] for r in res]), np.median([r["path"] for r in res])
            med.append(mi)
            cells.append(f"{mi:.3f} ({mp:.3f})")
        bounded = med[1:]
        trend = "yes" if all(b >= c - 1e-9 for b, c in zip(bounded, bounded[1:])) else "no"
        print(f"| {v} | " + " | ".join(cells) + f" | {trend} |", flush=True)
    dur = "full rectangle" if args.duration is None else f"first {args.duration:g} s"
    print(f"RMS TCP error [mm] against the ideal motion (against the desired path); {args.seeds} seed(s), {dur}, "
          f"config {args.config or 'bundled defaults'}; wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
