"""fit-bound --deficit: near rest the table either compensates the feed-forward's sign deficit
and the breakaway floor (compensate) or is the fitted bound on the misfit alone, the deficit
going to the nominal plant (nominal, the default)."""

import numpy as np

from bcfe_cli._common import run_guarded
from bcfe_cli.main import app
from bcfe_tools.bounds.demand import sign_deficit
from bcfe_tools.bounds.near_rest import DEFAULT_DEFICIT, NOMINAL
from bcfe_tools.bounds.pipeline import fit_bounds
from bcfe_tools.bounds.synthetic import write_identify_folder
from bcfe_tools.friction import StaticParams


def test_the_two_modes_differ_near_rest_only(tmp_path):
    ident = write_identify_folder(tmp_path / "ident")
    nominal = fit_bounds(ident, out=tmp_path / "nominal", plots=False)
    comp = fit_bounds(ident, out=tmp_path / "comp", plots=False, deficit="compensate")
    assert DEFAULT_DEFICIT == NOMINAL and nominal.config.provenance["deficit"] == "nominal"
    n, c = nominal.joints["joint0"], comp.joints["joint0"]
    np.testing.assert_array_equal(n.table.value, n.fit.table.value)  # the fitted bound itself
    p = StaticParams(10.0, 0.0, 0.5)
    at_rest = float(c.table.evaluate(0.0))
    assert at_rest >= 1.2 * 12.0 - 1e-6  # the breakaway floor, margin x Fs
    assert at_rest >= float(n.table.evaluate(0.0)) + float(sign_deficit(p, 0.0)) - 1e-6
    v = np.geomspace(0.2, 1.0, 20)  # far from rest both are the fit
    np.testing.assert_allclose(c.table.evaluate(v), n.table.evaluate(v), atol=1e-9)


def test_an_unknown_mode_is_refused_before_any_output(tmp_path, capsys):
    ident = write_identify_folder(tmp_path / "ident")
    assert run_guarded(app, ["fit-bound", str(ident), "--out", str(tmp_path / "fb"), "--deficit", "both"]) == 2
    err = capsys.readouterr().err
    assert "--deficit both: expected one of nominal, compensate" in err
    assert not (tmp_path / "fb").exists()
