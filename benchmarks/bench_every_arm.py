"""Every fixed-base arm of example-robot-data through `bcfe init-robot` → `bcfe identify`
(every joint, the default sweep design) against the plant's truth.

For each arm: `init-robot` writes the generic plant profile (the simulated arm's ground
truth, scaled from the model's effort limits and gear ratios); `identify` sweeps every joint
of that plant and fits; this script then compares the identified LuGre parameters with the
profile (the targets of docs/identify.md and tests/test_identify_accuracy.py: Fc, Fs, σ2
within 5 %, vs within 20 %, σ0 within 30 %). An arm that init-robot or identify refuses is
listed with its one-line reason. A parameter identification.json flags as not identified,
or as biased by the sweep pose (``pose_bias``: the load and the one sweep position, with its
estimated bias), is listed as flagged, not as a miss — the pose-biased one only while its
error stays within the larger of the target and the flag's stated bias. Prints a markdown
table (docs/robots.md) and, with --details, every joint's errors.

    python -W ignore benchmarks/bench_every_arm.py [--arms ur5,panda] [--workers 2] [--out /tmp/every-arm] [--details] [--reuse]

Only this script reads the plant profile; identification sees the simulated sensors alone.
"""
from __future__ import annotations

import argparse
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

#: Targets: largest relative error per LuGre parameter (docs/identify.md).
TOL = {"Fc": 0.05, "Fs": 0.05, "sigma2": 0.05, "vs": 0.20, "sigma0": 0.30}

#: name → (URDF inside example-robot-data's robots/ folder, extra init-robot options, the
#: file identify gets: None = the URDF itself, else a name init-robot writes into its folder)
ARMS = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", [], None),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", [], None),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", [], None),
    "panda": ("panda_description/urdf/panda.urdf", [], None),
    "xarm7": ("xarm_description/urdf/xarm7.urdf", [], None),
    "z1": ("z1_description/urdf/z1.urdf", [], None),
    "so100": ("so_arm_description/urdf/so100.urdf", [], None),
    "so101": ("so_arm_description/urdf/so101.urdf", [], None),
    "kinova": ("kinova_description/robots/kinova.urdf", [], None),
    "baxter-left": ("baxter_description/urdf/baxter.urdf", ["--arm", "left"], "baxter_left.urdf"),
    "double-pendulum": ("double_pendulum_description/urdf/double_pendulum.urdf", [], None),
    "asr-twodof": ("asr_twodof_description/urdf/TwoDofs.urdf", [], None),
    "finger-edu": ("finger_edu_description/robots/finger_edu.urdf", [], None),
}


def _last_line(text: str) -> str:
    lines = [ln.strip() for ln in text.strip().splitlines() if ln.strip()]
    errs = [ln for ln in lines if ln.startswith("error:")]
    return (errs[-1] if errs else (lines[-1] if lines else ""))[:300]


def run_arm(name: str, root: Path, out: Path, workers: int, reuse: bool = False) -> dict:
    """init-robot → identify on one arm → {name, joints, wall_s, errors: joint → {param: rel}, refused}.
    ``reuse``: an arm whose identification.json is already under ``out`` is read, not rerun
    (its wall time is then the one recorded in the file's timings)."""
    from bcfe_tools.plant import load_profile

    urdf, extra, chain = ARMS[name]
    model = root / urdf
    folder = out / name
    gen = folder / "gen"
    done = folder / "identify" / "identification.json"
    if reuse and done.is_file() and (gen / "plant.toml").is_file():
        doc = json.loads(done.read_text())
        wall = float(doc.get("timings_s", {}).get("total", float("nan")))
    else:
        if folder.exists():
            shutil.rmtree(folder)
        folder.mkdir(parents=True)
        t0 = time.perf_counter()
        p = subprocess.run(["bcfe", "init-robot", str(model), "--out", str(gen), *extra], capture_output=True,
                           text=True)
        if p.returncode != 0:
            return {"name": name, "refused": f"init-robot: {_last_line(p.stderr)}", "wall_s": time.perf_counter() - t0}
        robot = str(gen / chain) if chain else str(model)
        p = subprocess.run(["bcfe", "identify", "--robot", robot, "--plant", str(gen / "plant.toml"), "--out",
                            str(folder / "identify"), "--workers", str(workers), "--json"],
                           capture_output=True, text=True)
        wall = time.perf_counter() - t0
        if p.returncode != 0:
            return {"name": name, "refused": f"identify: {_last_line(p.stderr)}", "wall_s": wall}
        doc = json.loads(p.stdout)
    truth = load_profile(str(gen / "plant.toml"))
    errors, flagged, biased = {}, {}, {}
    for joint, res in doc["joints"].items():
        got, true = res.get("lugre") or res.get("lugre_steady") or {}, truth.joints[joint]
        flagged[joint] = [k for k in TOL if f"lugre.{k}" in (res.get("not_identified") or []) or got.get(k) is None]
        pb = res.get("pose_bias") or {}
        biased[joint] = {k: float(pb["bound"]) for k in pb.get("parameters", []) if pb.get("flagged")}
        errors[joint] = {k: ((got[k] - getattr(true, k)) / getattr(true, k)) if got.get(k) is not None else None
                         for k in TOL}
    return {"name": name, "joints": len(errors), "wall_s": wall, "errors": errors, "flagged": flagged,
            "biased": biased, "method": doc.get("method"), "refused": None}


def _verdict(res: dict) -> tuple[str, list[str]]:
    """"all targets met", or the misses; a parameter identification.json flags as not
    identified is reported as flagged, not as a miss (its value is not claimed); one it flags
    as pose-biased (``pose_bias``) likewise while its error is within the larger of the target
    and the flag's stated bias (beyond that the flag does not explain it: a miss)."""
    misses, flags, biased = [], [], []
    for joint, errs in res["errors"].items():
        for k, tol in TOL.items():
            e = errs[k]
            bound = res.get("biased", {}).get(joint, {}).get(k)
            if k in res["flagged"][joint]:
                flags.append(f"{joint} {k}")
            elif abs(e) > tol and bound is not None and abs(e) <= bound:
                biased.append(f"{joint} {k} {100 * e:+.1f} % (flag ≤ {100 * bound:.1f} %)")
            elif abs(e) > tol:
                misses.append(f"{joint} {k} {100 * e:+.1f} %" + ("" if bound is None else
                                                                 f" (beyond its pose-bias flag {100 * bound:.1f} %)"))
    text = "all targets met" if not misses else f"{len(misses)} miss(es): " + "; ".join(misses)
    if biased:
        text += f"{'' if misses else ' where not pose-biased'}; flagged pose-biased: " + "; ".join(biased)
    if flags:
        text += f"{'' if misses or biased else ' where identified'}; flagged not identified: " + ", ".join(flags)
    return text, misses


def main() -> None:
    from bcfe_tools.robots.catalog import example_robot_data_dir

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--arms", default=",".join(ARMS), help="comma-separated subset of: " + ", ".join(ARMS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", type=Path, default=Path("/tmp/every-arm"))
    ap.add_argument("--details", action="store_true", help="also every joint's relative errors")
    ap.add_argument("--reuse", action="store_true", help="read the arms already identified under --out")
    args = ap.parse_args()
    root = example_robot_data_dir()
    if root is None:
        sys.exit("example-robot-data is not installed (pip install example-robot-data)")
    results = []
    for name in args.arms.split(","):
        if name not in ARMS:
            sys.exit(f"unknown arm '{name}' (expected one of: {', '.join(ARMS)})")
        print(f"{name} …", file=sys.stderr, flush=True)
        res = run_arm(name, root, args.out, args.workers, args.reuse)
        results.append(res)
        print(f"{name}: {res.get('refused') or _verdict(res)[0]} ({res['wall_s']:.0f} s)", file=sys.stderr, flush=True)
        if res.get("method") == "trajectory":
            print(f"  method trajectory: see {args.out / name / 'identify' / 'identification.json'} (method_reason)",
                  file=sys.stderr)
    print("| arm | joints | method | init-robot + identify [s] | largest |error| Fc / Fs / σ2 / vs / σ0 [%] | verdict |")
    print("|---|---|---|---|---|---|")
    for res in results:
        if res["refused"]:
            print(f"| {res['name']} | – | – | {res['wall_s']:.0f} | – | refused: {res['refused']} |")
            continue
        worst = []
        for k in TOL:
            vals = [abs(e[k]) for j, e in res["errors"].items() if e[k] is not None and k not in res["flagged"][j]]
            worst.append(f"{100 * max(vals):.1f}" if vals else "n/a")
        verdict, _ = _verdict(res)
        print(f"| {res['name']} | {res['joints']} | {res['method']} | {res['wall_s']:.0f} | {' / '.join(worst)} | {verdict} |")
    if args.details:
        for res in results:
            for joint, errs in (res.get("errors") or {}).items():
                cells = " ".join(f"{k} {'n/a' if e is None else f'{100 * e:+.1f}'}" for k, e in errs.items())
                bound = next(iter(res.get("biased", {}).get(joint, {}).values()), None)
                flag = "" if bound is None else f" (pose-bias flag on Fc, Fs: ≤ {100 * bound:.1f} %)"
                print(f"{res['name']} {joint}: {cells}{flag}")


if __name__ == "__main__":
    main()
