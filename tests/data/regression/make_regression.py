"""Pin the numbers of a short but real identify → fit-bound → run chain on the bundled Indy7.

``python tests/data/regression/make_regression.py`` rewrites ``expected.json`` beside this
file; ``tests/test_regression.py`` reruns :func:`chain` and compares. Regenerate only for an
intentional change of the physics, identification, bounds or controller, and say why in the
commit that does it.

The three stages go through the CLI (``run_guarded``), so a change of the library API only
touches the three thin functions below, never the stored numbers.
"""
from __future__ import annotations

import json
import math
import sys
import tempfile
from pathlib import Path

EXPECTED = Path(__file__).with_name("expected.json")
sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # tests/: blas_kernels
import blas_kernels  # noqa: E402

blas_kernels.pin()  # the same OpenBLAS kernels on every CPU, before numpy loads

IDENTIFY = ["--joints", "joint3,joint5", "--speeds", "6", "--plateau-s", "0.6", "--centres", "1",
            "--workers", "1", "--seed", "1"]
FIT_BOUND = ["--no-plots"]
# (name, scenario, extra options): the default runs (none, ff, bounded α, fitted f(q̇), nric) of
# both scenarios, shortened, plus small constant bounds where the λ law of eq. (10) splits often
RUNS = (("exp1", "exp1", []), ("exp2", "exp2", []), ("exp1-small-alpha", "exp1", ["--alpha", "1", "--alpha", "2.5"]))
DURATION = 2.0  # [s] of every run
# wall-clock figures and paths differ between runs: not pinned
VOLATILE = {"timings_s", "wall_time_s", "real_time_factor", "robot_model", "log_file", "config"}


def _cli(args: list[str]) -> None:
    from bcfe_cli._common import run_guarded
    from bcfe_cli.main import app

    code = run_guarded(app, args)
    if code != 0:
        raise RuntimeError(f"bcfe {' '.join(args)} exited {code}")


def identify(out: Path) -> dict:
    """identification.json of the short sweep and fit."""
    _cli(["identify", *IDENTIFY, "--out", str(out)])
    return json.loads((out / "identification.json").read_text())


def fit_bound(ident: Path, out: Path) -> dict:
    """The fitted config's feed-forward and bound tables, plus bounds.json."""
    from bcfe_tools.config import load_config

    _cli(["fit-bound", str(ident), *FIT_BOUND, "--out", str(out)])
    cfg = load_config(out / "bcfe.toml")
    friction = {j: (None if p is None else {"model": type(p).__name__, **{k: float(v) for k, v in vars(p).items()}})
                for j, p in cfg.friction.items()}
    bound = {j: {"velocity": [float(x) for x in b.velocity], "value": [float(x) for x in b.value]}
             for j, b in cfg.bound.items()}
    return {"friction": friction, "bound": bound, "bounds_json": json.loads((out / "bounds.json").read_text())}


def run(config: Path, scenario: str, options: list[str], out: Path) -> dict:
    """metrics.json of the runs of ``scenario`` (``options``: e.g. --alpha) under the fitted config."""
    _cli(["run", "--config", str(config), "--scenario", scenario, *options, "--duration", str(DURATION),
          "--no-traces", "--out", str(out)])
    return json.loads((out / "metrics.json").read_text())


def _clean(x, tmp: str):
    """Without wall-clock figures; the temporary folder written as <tmp>; non-finite floats as text."""
    if isinstance(x, dict):
        return {k: _clean(v, tmp) for k, v in x.items() if k not in VOLATILE}
    if isinstance(x, list):
        return [_clean(v, tmp) for v in x]
    if isinstance(x, float) and not math.isfinite(x):
        return repr(x)
    if isinstance(x, str):
        return x.replace(tmp, "<tmp>")
    return x


def chain() -> dict:
    """Run the whole chain in a temporary folder; the numbers, without wall-clock figures."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        doc = {"blas_cores": blas_kernels.core_names(), "numpy_simd": blas_kernels.numpy_simd(),
               "identify": identify(tmp / "identify")}
        doc["fit_bound"] = fit_bound(tmp / "identify", tmp / "fit-bound")
        doc["run"] = {name: run(tmp / "fit-bound" / "bcfe.toml", scenario, options, tmp / f"run-{name}")
                      for name, scenario, options in RUNS}
        return _clean(doc, str(tmp))


if __name__ == "__main__":
    EXPECTED.write_text(json.dumps(chain(), indent=1, sort_keys=True) + "\n")
    print(f"wrote {EXPECTED}", file=sys.stderr)
