"""Run folders: outputs appear only on success, and the newest stage output is found."""
from __future__ import annotations

import os

import pytest

from bcfe_tools.errors import RunError
from bcfe_tools.runs import latest_stage, staged_output


def test_failed_stage_leaves_nothing_behind(tmp_path):
    """An exception inside staged_output removes the temporary folder and creates no output."""
    out = tmp_path / "runs" / "20260101-000000-000" / "identify"
    with pytest.raises(ValueError):
        with staged_output(out) as tmp:
            (tmp / "half.json").write_text("{")
            raise ValueError("boom")
    assert not out.exists()
    assert not any((tmp_path / "runs").rglob("*half*"))


def test_successful_stage_is_moved_into_place_with_normal_permissions(tmp_path):
    """On success the files land in the output folder, which is not left private (0700)."""
    out = tmp_path / "a" / "identify"
    with staged_output(out) as tmp:
        (tmp / "x.txt").write_text("ok")
    assert (out / "x.txt").read_text() == "ok"
    umask = os.umask(0)
    os.umask(umask)
    assert out.stat().st_mode & 0o777 == 0o777 & ~umask


def test_latest_stage_finds_newest_and_explains_when_missing(tmp_path):
    """latest_stage returns the newest stamp's folder, and says which command to run if none."""
    with pytest.raises(RunError, match="bcfe identify"):
        latest_stage("identify", root=tmp_path)
    for stamp in ("20260101-000000-000", "20260102-000000-000"):
        (tmp_path / stamp / "identify").mkdir(parents=True)
    assert latest_stage("identify", root=tmp_path).parent.name == "20260102-000000-000"
