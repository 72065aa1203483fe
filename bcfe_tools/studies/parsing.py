"""`bcfe tune`'s command-line values as the study's types: number lists, the robustness
variation grid (checked with `bcfe run`'s own ranges) and the fitted family's settings."""
from __future__ import annotations

from bcfe_tools.errors import RunError
from bcfe_tools.studies.adapter import Variation


def parse_list(text: str, option: str) -> tuple[float, ...]:
    """``"0,3.5,7"`` -> (0.0, 3.5, 7.0); RunError naming ``option`` otherwise."""
    try:
        vals = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise RunError(f"{option} '{text}': expected comma-separated numbers, e.g. 0,3.5,7") from None
    if not vals:
        raise RunError(f"{option} '{text}': expected at least one number")
    return vals


def variation_grid(payload=(0.0,), friction_scale=(1.0,), model_error=(0.0,)) -> tuple[Variation, ...]:
    """Every combination of the given payloads [kg], friction scales [-] and model errors [-]
    (`bcfe run`'s --payload, --friction-scale, --model-error ranges, checked here)."""
    from bcfe_tools.scenarios.robustness import check_robustness  # `bcfe run`'s own range checks

    grid = tuple(dict.fromkeys(Variation(float(p_), float(f_), float(e_)) for p_ in payload for f_ in friction_scale
                               for e_ in model_error))
    for v in grid:
        check_robustness(1, *v)
    return grid


def parse_fit_settings(text: str) -> tuple[tuple[float, float], ...]:
    """``"0.99:1.2,0.999:1.5"`` -> ((0.99, 1.2), (0.999, 1.5)); RunError naming the option otherwise."""
    out = []
    for part in (p.strip() for p in text.split(",") if p.strip()):
        try:
            cov, mar = (float(x) for x in part.split(":"))
        except ValueError:
            raise RunError(f"--fit-settings '{part}': expected coverage:margin, e.g. 0.99:1.2") from None
        if not (0.0 < cov < 1.0 and mar > 0.0):
            raise RunError(f"--fit-settings '{part}': expected coverage in (0, 1) and margin > 0")
        out.append((cov, mar))
    return tuple(out)
