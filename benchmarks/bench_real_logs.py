"""Real-log failure modes (wrapped positions, one direction, short noisy runs, no plateaus, irregular sampling, solver noise, sensor bias, units) on synthetic logs (tests/synthlogs.py):
one table row per log with the exit code and what identification reported.

    python benchmarks/bench_real_logs.py [TAG]

Run on another checkout (PYTHONPATH pointing at its bcfe_tools and cli) to compare versions;
the rows are written for docs/your-robot-log.md's before/after table.
"""
import contextlib
import io
import json
import shutil
import sys
import tempfile
from pathlib import Path

import pandas as pd

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
import synthlogs as S
from bcfe_cli._common import run_guarded
from bcfe_cli.main import app


def ms(f):
    """t in milliseconds (D1)."""
    return f.assign(t=f["t"] * 1000)


def boolt(f):
    """A bool torque column (D2)."""
    return f.assign(tau_spin=f["tau_spin"] > 0)


def dt64(f):
    """A datetime64 time column (D3)."""
    return f.assign(t=pd.Timestamp("2026-01-01") + pd.to_timedelta(f["t"], unit="s"))


cases = {"1 wrapped q": (S.wrapped, ".csv"), "2 one direction": (lambda: S.sweep(both=False, q0=-2.0), ".csv"),
 "3 short noisy runs (mirrored)": (lambda: S.short_runs(mirrored=True), ".csv"), "4 Fourier excitation": (S.fourier, ".csv"),
 "4 slow continuous": (S.slow_continuous, ".csv"), "5 irregular 1-8 ms": (S.irregular, ".csv"),
 "6 data pulling Fc < 0": (lambda: S.sweep(truth={"Fc": -0.05, "Fv1": 2.0, "Fv2": 0.5}), ".csv"),
 "7 offset 0.2 N m": (lambda: S.sweep(offset=0.2), ".csv"),
 "D1 t in ms": (lambda: ms(S.sweep()), ".parquet"), "D2 bool tau": (lambda: boolt(S.sweep()), ".parquet"),
 "D3 datetime t": (lambda: dt64(S.sweep()), ".parquet")}
tag = sys.argv[1] if len(sys.argv) > 1 else "now"
work = Path(tempfile.mkdtemp(prefix="bcfe-real-logs-"))
for name, (gen, suf) in cases.items():
    f = gen(); p = str(work / f"{name.split()[0]}{suf}")
    f.to_csv(p, index=False) if suf == ".csv" else f.to_parquet(p, index=False)
    out = str(work / "out"); shutil.rmtree(out, ignore_errors=True)
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        code = run_guarded(app, ["identify","--log",p,"--robot",str(S.WHEEL),"--out",out,"--json"])
    s = so.getvalue()
    if code == 0:
        d = json.loads(s[s.index("{\n"):]); j = d["joints"]["spin"]
        st = j["static"]; lu = j["lugre_steady"]
        extra = ""
        try:
            from bcfe_tools.bounds.residuals import read_identification
            read_identification(out); fb = "fit-bound reads it"
        except Exception as e:
            fb = "fit-bound refuses: " + str(e)[:60]
        off = j.get("offset")
        print(f"| {name} | {tag} | exit 0 | Fc {st['Fc']:.4g}, Fv1 {st['Fv1']:.4g}, Fv2 {st['Fv2']:.3g}; LuGre Fs {lu['Fs']:.3g}, σ2 {lu['sigma2']:.3g}; "
              f"{j['n_plateaus']} plateaus; rms {j['static_rms']:.2g}; method {d.get('method','plateaus')}"
              + (f"; offset {off['value']:.3g} ± {off['stderr']:.1g}" if off else "") + f"; {len(j.get('not_identified', []))} flagged; {fb} |")
    else:
        err = " ".join(se.getvalue().split())
        err = err[err.find("error:"):][:170]
        print(f"| {name} | {tag} | exit {code} | {err} |")
