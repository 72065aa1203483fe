"""The one validation mechanism of bcfe's TOML files (controller config, plant profile).

Every file model derives from :class:`FileModel`: a frozen pydantic v2 model with
``extra="forbid"`` whose numeric fields carry their ranges as ``Field`` constraints. The
first :class:`pydantic.ValidationError` of a validation becomes one :class:`~bcfe_tools.errors.BcfeError`
line, ``<file>: key '<dotted.key>': <what is wrong> (<what was expected>)``, in
:func:`message` — the only place that turns pydantic's errors into words.
"""
from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Iterator
from typing import Annotated, Any, ClassVar

import numpy as np
from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, PlainSerializer, Strict
from pydantic import ValidationError, model_validator  # noqa: I001
from pydantic_core import PydanticCustomError

from bcfe_tools.errors import BcfeError

SOURCE: contextvars.ContextVar[str | None] = contextvars.ContextVar("bcfe_file_source", default=None)
_DEPTH: contextvars.ContextVar[int] = contextvars.ContextVar("bcfe_validation_depth", default=0)


def fail(at: str | int | tuple = (), msg: str = "") -> PydanticCustomError:
    """An error for a validator to raise: ``at`` extends the key (e.g. ``("KI", 2)``)."""
    at = at if isinstance(at, tuple) else (at,)
    return PydanticCustomError("bcfe", "{msg}", {"msg": msg, "at": at})


def describe(v: Any) -> str:
    """A value as a message shows it: ``string 'fast'``, ``boolean True``, ``an array of 5``."""
    if isinstance(v, (bool, np.bool_)):
        return f"boolean {bool(v)!r}"
    if isinstance(v, str):
        return f"string {v!r}"
    if isinstance(v, dict):
        return "a table"
    if isinstance(v, (list, tuple, np.ndarray)):
        return f"an array of {len(v)}"
    return f"{type(v).__name__} {v!r}"


def dotted(loc: tuple) -> str:
    """``("nric", "KI", 2)`` -> ``nric.KI[2]``."""
    out = ""
    for p in loc:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _range(x: Any, ctx: dict) -> str:
    (op, lim), = ((k, v) for k, v in ctx.items() if k in ("gt", "ge", "lt", "le"))
    rel = {"gt": ">", "ge": "≥", "lt": "<", "le": "≤"}[op]
    what = "negative" if (op in ("gt", "ge") and lim == 0 and isinstance(x, (int, float)) and x < 0) else "out of range"
    return f"{what} value {float(x):g} (expected {rel} {lim:g})"


def message(err: dict) -> tuple[tuple, str]:
    """(key path, text) of one pydantic error dict."""
    t, loc, ctx, v = err["type"], tuple(err["loc"]), err.get("ctx") or {}, err.get("input")
    if t == "bcfe":
        return loc + tuple(ctx["at"]), ctx["msg"]
    if t == "missing":
        return loc, "missing (required)"
    if t == "extra_forbidden":
        return loc, "unknown key"
    if t in ("float_type", "float_parsing"):
        return loc, f"expected a number, got {describe(v)}"
    if t in ("int_type", "int_parsing", "int_from_float"):
        return loc, f"expected an integer, got {describe(v)}"
    if t == "bool_type":
        return loc, f"expected true or false, got {describe(v)}"
    if t in ("string_type", "string_too_short"):
        return loc, f"expected a non-empty string, got {describe(v)}" if t == "string_too_short" \
            else f"expected a string, got {describe(v)}"
    if t in ("list_type", "tuple_type"):
        return loc, f"expected an array of numbers, got {describe(v)}"
    if t in ("dict_type", "model_type", "model_attributes_type", "dataclass_type"):
        key = dotted(loc)
        return loc, f"expected a table ([{key}]), got {describe(v)}"
    if t == "finite_number":
        return loc, f"expected a finite number, got {v!r}"
    if t in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        return loc, _range(v, ctx)
    if t in ("too_short", "too_long"):
        n = ctx.get("min_length") if t == "too_short" else ctx.get("max_length")
        exact = "min_length" in ctx and "max_length" in ctx
        return loc, f"wrong length {ctx.get('actual_length')} (expected {'' if exact else 'at least ' if t == 'too_short' else 'at most '}{n} values)"
    if t == "literal_error":
        return loc, f"unknown value {v!r} (expected one of: {ctx.get('expected')})"
    if t in ("value_error", "assertion_error"):
        return loc, err["msg"].removeprefix("Value error, ").removeprefix("Assertion failed, ")
    return loc, err["msg"]


def to_error(exc: ValidationError, error: type[BcfeError], rename: dict | None = None,
             prefix: tuple = ()) -> BcfeError:
    """The first error of ``exc`` as ``error("<file>: key 'a.b': ...")`` (file from :data:`SOURCE`)."""
    loc, text = message(exc.errors(include_url=False)[0])
    if rename and loc and loc[0] in rename:
        loc = rename[loc[0]] + loc[1:]
    key = dotted(prefix + loc)
    src = SOURCE.get() or "<config>"
    return error(f"{src}: key '{key}': {text}" if key else f"{src}: {text}")


@contextlib.contextmanager
def source(name: str | None) -> Iterator[None]:
    """Name the file being read in every message raised inside the block."""
    token = SOURCE.set(None if name is None else str(name))
    try:
        yield
    finally:
        SOURCE.reset(token)


@contextlib.contextmanager
def _outermost(cls) -> Iterator[None]:
    """The outermost validation raises ``cls._error``; nested ones let pydantic collect the error."""
    depth = _DEPTH.get()
    token = _DEPTH.set(depth + 1)
    try:
        yield
    except ValidationError as exc:
        if depth:
            raise
        raise to_error(exc, cls._error, cls._rename) from None
    finally:
        _DEPTH.reset(token)


class _Validated(type(BaseModel)):
    """Building a model in code (``NricGains(K=...)``) raises the model's BcfeError too; a
    model's ``_positional`` field names may be given positionally."""

    def __call__(cls, *args: Any, **kw: Any):
        kw.update(zip(cls._positional, args, strict=False))
        with _outermost(cls):
            return super().__call__(**kw)


class FileModel(BaseModel, metaclass=_Validated):
    """Base of every model read from a TOML file: frozen, unknown keys refused (listing the
    known ones), and a ValidationError of the outermost validation raised as ``_error``."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, arbitrary_types_allowed=True)
    _error: ClassVar[type[BcfeError]] = BcfeError
    _rename: ClassVar[dict[str, tuple]] = {}  # field -> key path in the file, for messages
    _positional: ClassVar[tuple[str, ...]] = ()

    @classmethod
    def model_validate(cls, obj: Any, **kw: Any):
        with _outermost(cls):
            return super().model_validate(obj, **kw)

    @model_validator(mode="before")
    @classmethod
    def _known_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = tuple(cls.model_fields)
            for k in data:
                if k not in known:
                    raise fail(k, f"unknown key (expected one of: {', '.join(known)})")
        return data


@contextlib.contextmanager
def nested() -> Iterator[None]:
    """Run a validation inside a validator: its ValidationError propagates (see :func:`reraise`)."""
    token = _DEPTH.set(_DEPTH.get() + 1)
    try:
        yield
    finally:
        _DEPTH.reset(token)


def reraise(exc: ValidationError) -> PydanticCustomError:
    """The first error of a nested validation as an error of the current key."""
    loc, text = message(exc.errors(include_url=False)[0])
    return fail(loc, text)


# ---- value types shared by the file models -------------------------------------------------

def _listify(v: Any) -> Any:
    return v.tolist() if isinstance(v, np.ndarray) else list(v) if isinstance(v, tuple) else v


def _array(v: list[float]) -> np.ndarray:
    a = np.array(v, dtype=float)
    a.setflags(write=False)
    return a


def _floats(a) -> list[float]:
    return [float(x) for x in a]


def Number(**limits) -> Any:
    """A finite number (an int is accepted, a boolean or a string is not) with ``Field`` limits."""
    return Annotated[float, Strict(), Field(**limits)]


def _exactly(n: int):
    def check(v: Any) -> Any:
        if isinstance(v, list) and len(v) != n:
            raise fail((), f"wrong length {len(v)} (expected {n} values)")
        return v
    return check


def Vector(n: int | None = None, **limits) -> Any:
    """A read-only float array from a TOML array of numbers (exactly ``n`` when given, else at
    least one); each element within the ``Field`` ``limits``."""
    length = [BeforeValidator(_exactly(n))] if n is not None else [Field(min_length=1)]
    return Annotated[list[Number(**limits)], *length, BeforeValidator(_listify), AfterValidator(_array),
                     PlainSerializer(_floats)]


Integer = Annotated[int, Strict()]
String = Annotated[str, Strict()]
Boolean = Annotated[bool, Strict()]
