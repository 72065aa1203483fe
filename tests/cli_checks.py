"""Checks shared by the CLI tests: a refusal is one line on stderr, no traceback."""
from __future__ import annotations

#: A `bcfe identify` short enough for tests that only need it to start (or to be refused).
ID_SHORT = ["identify", "--joints", "joint3", "--speeds", "2", "--plateau-s", "0.3", "--centres", "1",
            "--workers", "1"]


def one_line_error(capsys, *needles, absent=(), no_progress: bool = False) -> str:
    """The captured output is one `error:` line on stderr holding every string of ``needles``
    and none of ``absent``, and no traceback anywhere; ``no_progress``: nothing on stdout shows
    work that began (no progress percentage). Returns the line, whitespace folded."""
    cap = capsys.readouterr()
    err = " ".join(cap.err.split())
    assert "Traceback" not in cap.err + cap.out
    assert err.startswith("error:") and err.count("error:") == 1, cap.err
    for n in needles:
        assert n in err, (n, err)
    for n in absent:
        assert n not in err, (n, err)
    if no_progress:
        assert "%" not in cap.out
    return err
