"""Closing figures of `bcfe fit-bound` from real sweeps on the simulated plant (docs/bounds.md).

Runs `bcfe identify` twice with different seeds (the fit sweep and the held-out sweep), fits
the bounds on the first, and prints per joint: the bins, the in-sample and held-out coverage
(held-out residuals taken against the *fitted config's* feed-forward), and the ratio of the
mean bound to the constant bounds (equal overall coverage; requested coverage in every bin).
The tables are the statistical part alone (``pose=False``: fit-bound's pose term, a stated
term for loads and positions the sweep does not visit, is not what these figures measure).

    python benchmarks/report_bounds.py                       # seeds 3 (fit) and 4 (held out), all joints
    python benchmarks/report_bounds.py --fit-seed 1 --held-seed 2 --joints joint0,joint3 --out /tmp/rb

Identify folders are reused when they exist under --out (delete them to re-run the sweeps).
Prints markdown; nothing here is asserted (tests/test_bounds*.py hold the checks).
"""
from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path


def identify(out: Path, seed: int, joints: str | None, workers: int) -> tuple[Path, float]:
    folder = out / f"identify-seed{seed}"
    if (folder / "residuals.parquet").is_file():
        return folder, float("nan")
    cmd = ["bcfe", "identify", "--seed", str(seed), "--out", str(folder), "--workers", str(workers)]
    if joints:
        cmd += ["--joints", joints]
    print(f"$ {' '.join(cmd)}", file=sys.stderr, flush=True)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, stdout=subprocess.DEVNULL)
    if proc.returncode != 0:
        sys.exit(f"bcfe identify failed (exit {proc.returncode})")
    return folder, time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fit-seed", type=int, default=3)
    ap.add_argument("--held-seed", type=int, default=4)
    ap.add_argument("--joints", default=None, help="comma-separated subset (default: all)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/out/bounds"))
    ap.add_argument("--models", default="static,lugre")
    ap.add_argument("--margins", default="1.2,1.0")
    args = ap.parse_args()

    from bcfe_tools.bounds.holdout import held_out_coverage
    from bcfe_tools.bounds.pipeline import fit_bounds

    args.out.mkdir(parents=True, exist_ok=True)
    fit_dir, t_a = identify(args.out, args.fit_seed, args.joints, args.workers)
    held_dir, t_b = identify(args.out, args.held_seed, args.joints, args.workers)
    print(f"# bcfe fit-bound on real sweeps (fit seed {args.fit_seed}, held-out seed {args.held_seed})\n")
    print(f"command: `python benchmarks/report_bounds.py --fit-seed {args.fit_seed} --held-seed {args.held_seed}"
          + (f" --joints {args.joints}" if args.joints else "") + "`; identify wall times "
          f"{t_a:.1f} s, {t_b:.1f} s (nan = reused)\n")
    for model in args.models.split(","):
        for margin in (float(m) for m in args.margins.split(",")):
            t0 = time.perf_counter()
            res = fit_bounds(fit_dir, model=model, margin=margin, out=args.out / f"fit-bound-{model}-m{margin:g}",
                             holdout=held_dir, overwrite=True, pose=False)
            dt = time.perf_counter() - t0
            print(f"## --model {model} --margin {margin:g} (coverage 0.99, confidence 0.95; fit + plots "
                  f"{dt:.2f} s)\n")
            print("mean f over the data's |q̇| range: uniform in |q̇| / uniform in log |q̇| / over the samples; "
                  "ratio = that mean / the constant\n")
            print("| joint | bins | in-sample cov. | held-out cov. | worst held-out bin | mean f [N m] | "
                  "const. equal overall cov. [N m] | ratio (lin / log / samples) | const. 99 % every bin ×margin [N m] "
                  "| ratio (lin / log / samples) |")
            print("|---|---|---|---|---|---|---|---|---|---|")
            for j, jb in res.joints.items():
                c, h = jb.comparison, res.held_out.get(j)
                worst = "" if h is None or h.worst_edges is None else \
                    f"{h.worst_bin:.2%} at {h.worst_edges[0]:.3g}–{h.worst_edges[1]:.3g}"
                held = "—" if h is None else f"{h.coverage:.2%}"
                print(f"| {j} | {len(jb.bins)} | {c.coverage:.2%} | {held} | {worst} | "
                      f"{c.mean_lin:.3g} / {c.mean_log:.3g} / {c.mean_samples:.3g} | {c.constant:.3g} | "
                      f"{c.ratio_lin:.3f} / {c.ratio_log:.3f} / {c.ratio_samples:.3f} | {c.constant_bins:.3g} | "
                      f"{c.ratio_bins_lin:.3f} / {c.ratio_bins_log:.3f} / {c.ratio_bins_samples:.3f} |")
            print()
    # the paper's constant bound for reference, against the static feed-forward fitted on the fit sweep
    res = fit_bounds(fit_dir, constant=15.0, out=args.out / "fit-bound-constant15", plots=False,
                     overwrite=True)
    held = held_out_coverage(res.config, held_dir, with_deficit=False)  # what fit-bound's default table bounds: r
    print("## the paper's constant bound α = 15, w = (1, 1, 1, .5, .5, .5), static feed-forward\n")
    print("| joint | bound [N m] | in-sample cov. | held-out cov. |")
    print("|---|---|---|---|")
    for j, jb in res.joints.items():
        hc = "—" if j not in held else f"{held[j].coverage:.2%}"
        print(f"| {j} | {jb.table.value[0]:.3g} | {jb.coverage:.2%} | {hc} |")
    print(f"\nfigures and configs: {args.out}/fit-bound-*/")


if __name__ == "__main__":
    main()
