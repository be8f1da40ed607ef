"""Specs read from config: dataclasses whose fields carry declarative rules, one reader.

Every setting that comes from a config file or the command line (a search preset, a
refinement schedule, a sweep, a run's trajectory, a task, a robot parameter, limits) is a
dataclass whose fields declare a :class:`Rule` with :func:`field`. One reader,
:func:`from_config`, turns a mapping into such a dataclass: it rejects keys that name no
field, checks and converts every value by its rule, and raises a one-line
:class:`~jaxpallet.errors.ConfigError` that names the setting and the bad value, e.g.
``search.population_size = 1 must be a whole number >= 2``. Rules that tie several fields
together live in the class's ``check(prefix)`` method, which :func:`from_config` calls last.
"""

from __future__ import annotations

import abc
import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from jaxpallet.errors import ConfigError


class Invalid(Exception):
    """Raised by a rule with the reason a value is bad (the caller adds the setting's name)."""

    def __init__(self, why: str, value: Any = dataclasses.MISSING):
        super().__init__(why)
        self.why = why
        self.value = value  # the value as converted, when the message should show that


def plain(cfg: Any) -> Any:
    """OmegaConf containers to plain dicts and lists (no-op for plain data)."""
    try:
        from omegaconf import DictConfig, ListConfig, OmegaConf
    except ImportError:  # pragma: no cover - omegaconf comes with hydra-core
        return cfg
    if isinstance(cfg, DictConfig | ListConfig):
        return OmegaConf.to_container(cfg, resolve=True)
    return cfg


def show(value: Any) -> str:
    """A value as an error message shows it: lists for arrays, repr for the rest."""
    if isinstance(value, np.ndarray) or type(value).__module__.startswith("jax"):
        return str(np.asarray(value).tolist())
    return repr(value)


def choices_text(choices: Sequence[Any]) -> str:
    """``a, b or c``."""
    items = [str(c) for c in choices]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " or " + items[-1]


# ----------------------------------------------------------------------------- rules


class Rule(abc.ABC):
    """Checks and converts one value; raises :class:`Invalid` with the reason."""

    @abc.abstractmethod
    def __call__(self, value: Any) -> Any: ...


def _is_whole(value: Any) -> bool:
    if isinstance(value, bool):
        return False
    if isinstance(value, int | np.integer):
        return True
    return isinstance(value, float | np.floating) and math.isfinite(value) and float(value).is_integer()


@dataclasses.dataclass(frozen=True)
class Whole(Rule):
    """A whole number, at least ``min`` (and at most ``max``)."""

    min: int | None = None
    max: int | None = None

    def __call__(self, value: Any) -> int:
        ok = _is_whole(value) and (self.min is None or value >= self.min) and (self.max is None or value <= self.max)
        if not ok:
            if self.max is not None:
                raise Invalid(f"must be a whole number in [{self.min}, {self.max}]")
            raise Invalid("must be a whole number" + (f" >= {self.min}" if self.min is not None else ""))
        return int(value)


@dataclasses.dataclass(frozen=True)
class Real(Rule):
    """A finite real number within optional bounds (``above``: strictly greater than)."""

    min: float | None = None
    max: float | None = None
    above: float | None = None
    note: str = ""

    def __call__(self, value: Any) -> float:
        if isinstance(value, bool | str):
            raise Invalid("is not a number")
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise Invalid("is not a number") from None
        if not math.isfinite(x):
            raise Invalid("is not a finite number")
        note = f" {self.note}" if self.note else ""
        if self.min is not None and self.max is not None and not self.min <= x <= self.max:
            raise Invalid(f"must be in [{self.min:g}, {self.max:g}]{note}")
        if self.min is not None and x < self.min:
            raise Invalid(f"must be a finite number >= {self.min:g}{note}")
        if self.max is not None and x > self.max:
            raise Invalid(f"must be <= {self.max:g}{note}")
        if self.above is not None and not x > self.above:
            raise Invalid(f"must be > {self.above:g}{note}")
        return x


@dataclasses.dataclass(frozen=True)
class Choice(Rule):
    """One of a fixed set of values."""

    choices: tuple[Any, ...]

    def __call__(self, value: Any) -> Any:
        if value not in self.choices:
            raise Invalid(f"must be {'one of ' if len(self.choices) > 2 else ''}{choices_text(self.choices)}")
        return value


@dataclasses.dataclass(frozen=True)
class Flag(Rule):
    """true or false."""

    def __call__(self, value: Any) -> bool:
        if not isinstance(value, bool | np.bool_):
            raise Invalid("must be true or false")
        return bool(value)


@dataclasses.dataclass(frozen=True)
class Text(Rule):
    """A non-empty string (numbers are taken as their text, as YAML may give them)."""

    def __call__(self, value: Any) -> str:
        if isinstance(value, bool) or not isinstance(value, str | int | float) or str(value) == "":
            raise Invalid("must be a non-empty text")
        return str(value)


@dataclasses.dataclass(frozen=True)
class Reals(Rule):
    """A non-empty list of finite numbers, each > ``above`` if given, as a tuple."""

    above: float | None = None
    length: int | None = None

    def __call__(self, value: Any) -> tuple[float, ...]:
        if isinstance(value, str) or not isinstance(value, Sequence | np.ndarray):
            raise Invalid("must be a list of numbers")
        try:
            out = tuple(float(x) for x in value)
        except (TypeError, ValueError):
            raise Invalid("must be a list of numbers") from None
        if self.length is not None and len(out) != self.length:
            raise Invalid(f"must hold {self.length} numbers")
        if not out:
            raise Invalid("must hold at least one number")
        if not all(math.isfinite(x) and (self.above is None or x > self.above) for x in out):
            raise Invalid("must all be finite" + (f" and > {self.above:g}" if self.above is not None else ""))
        return out


@dataclasses.dataclass(frozen=True)
class Wholes(Rule):
    """A non-empty list of whole numbers, each at least ``min``, as a tuple."""

    min: int | None = None

    def __call__(self, value: Any) -> tuple[int, ...]:
        if isinstance(value, str) or not isinstance(value, Sequence) or not value:
            raise Invalid("must be a non-empty list of whole numbers")
        if not all(_is_whole(x) and (self.min is None or x >= self.min) for x in value):
            raise Invalid("must be a list of whole numbers" + (f" >= {self.min}" if self.min is not None else ""))
        return tuple(int(x) for x in value)


@dataclasses.dataclass(frozen=True)
class Items(Rule):
    """A non-empty list, each item checked by the inner rule, as a tuple."""

    rule: Rule

    def __call__(self, value: Any) -> tuple[Any, ...]:
        if isinstance(value, str) or not isinstance(value, Sequence) or not value:
            raise Invalid("must be a non-empty list")
        out = []
        for i, item in enumerate(value):
            try:
                out.append(self.rule(item))
            except Invalid as exc:
                raise Invalid(f"has item {i} = {show(item)}, which {exc.why}") from None
        return tuple(out)


@dataclasses.dataclass(frozen=True)
class Maybe(Rule):
    """``null`` or a value the inner rule accepts."""

    rule: Rule

    def __call__(self, value: Any) -> Any:
        return None if value is None else self.rule(value)


@dataclasses.dataclass(frozen=True)
class Nested(Rule):
    """A mapping read as the spec ``cls`` (its settings prefixed by this one's name);
    ``cls`` None: the spec that holds the field (a spec made of specs of its own kind)."""

    cls: type | None = None

    def __call__(self, value: Any) -> Any:  # the prefix is added by check_value
        raise AssertionError("Nested is read by check_value")  # pragma: no cover


@dataclasses.dataclass(frozen=True)
class Array(Rule):
    """A float64 array of a given shape (None: any), with an optional sign rule.

    ``sign``: ``"positive"`` (> 0), ``"nonnegative"`` (>= 0), ``"unit"`` (each element
    -1, 0 or +1) or None (finite). ``what`` describes the expected shape in messages;
    ``allow_inf`` admits +inf (for a bound, "none").
    """

    shape: tuple[int, ...] | None = None
    sign: str | None = None
    what: str = ""
    max: float | None = None
    note: str = ""
    allow_inf: bool = False

    def __call__(self, value: Any) -> Any:
        import jax.numpy as jnp

        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise Invalid("is not a number") from None
        if self.shape is not None and arr.shape != self.shape:
            raise Invalid(f"must be {self.what or f'an array of shape {self.shape}'}", arr)
        note = f" {self.note}" if self.note else ""
        why = None
        if not np.all(np.isfinite(arr) | (self.allow_inf & (arr == np.inf))):
            why = "is not a finite number" + (" (or .inf)" if self.allow_inf else "")
        elif self.sign == "positive" and not np.all(arr > 0):
            why = f"must be > 0{note}"
        elif (self.sign == "nonnegative" and not np.all(arr >= 0)) or (self.max is not None and not np.all(arr <= self.max)):
            why = f"must be >= 0{note}" if self.max is None else f"must be in [0, {self.max}]{note}"
        elif self.sign == "unit" and not np.all(np.isin(arr, (-1.0, 0.0, 1.0))):
            why = "must hold only -1, 0 or +1"
        if why is not None:
            raise Invalid(why, arr)
        return jnp.asarray(arr)


def field(
    default: Any = dataclasses.MISSING,
    *,
    rule: Rule | None = None,
    unit: str = "",
    static: bool = False,
    added: str = "",
    fingerprinted: bool = True,
    **kwargs: Any,
):
    """A dataclass field with its rule, its SI unit (for messages), for pytree dataclasses
    whether it is static metadata rather than a leaf, the version that added it (a field
    added after records were first written: see :func:`settings`) and whether it is part
    of a result's fingerprint (``fingerprinted=False``: a setting of how a result is
    computed that cannot change it, such as a program's buffer sizes)."""
    metadata = {"rule": rule, "unit": unit, "static": static, "added": added, "fingerprinted": fingerprinted}
    if default is not dataclasses.MISSING:
        kwargs["default"] = default
    return dataclasses.field(metadata=metadata, **kwargs)


# ----------------------------------------------------------------------------- reading


def bad(path: str, value: Any, why: str, unit: str = "") -> ConfigError:
    """The one-line error for a bad setting: ``<path> = <value>[ unit] <why>``."""
    unit_text = f" {unit}" if unit and unit != "1" else ""
    return ConfigError(f"{path} = {show(value)}{unit_text} {why}")


def check_value(path: str, value: Any, rule: Rule | None, unit: str = "", owner: type | None = None) -> Any:
    """Check and convert ``value`` by ``rule``; a bad value raises ConfigError naming ``path``.
    ``owner``: the spec whose field this is (what a :class:`Nested` of None reads)."""
    if rule is None:
        return value
    if isinstance(rule, Maybe) and isinstance(rule.rule, Nested | Items):
        return None if value is None else check_value(path, value, rule.rule, unit, owner)
    if isinstance(rule, Nested):
        return from_config(rule.cls or owner, value, path)
    if isinstance(rule, Items) and isinstance(rule.rule, Nested):
        if isinstance(value, str | Mapping) or not isinstance(value, Sequence) or not value:
            raise bad(path, value, "must be a non-empty list of settings")
        return tuple(from_config(rule.rule.cls or owner, item, f"{path}[{i}]") for i, item in enumerate(value))
    try:
        return rule(value)
    except Invalid as exc:
        raise bad(path, value if exc.value is dataclasses.MISSING else exc.value, exc.why, unit) from None


def from_config(cls: type, cfg: Any, prefix: str) -> Any:
    """Build the spec ``cls`` from a mapping (a dict or an OmegaConf node).

    Keys that name no field are an error listing the known ones; a field without a default
    that is missing is an error; every value (defaults included) is checked and converted
    by its field's rule; then the
    class's ``check(prefix)`` (if it has one) checks what ties fields together. A spec
    instance is accepted too and checked again (a spec built in Python skips no rule).

    Raises:
      ConfigError: one line naming ``<prefix>.<field>`` and the bad value.
    """
    if isinstance(cfg, cls):
        cfg = {f.name: getattr(cfg, f.name) for f in dataclasses.fields(cls)}
        cfg = {k: _as_plain(v) for k, v in cfg.items()}
    cfg = plain(cfg)
    if cfg is None:
        cfg = {}
    if not isinstance(cfg, Mapping):
        raise ConfigError(f"{prefix} = {show(cfg)} must be a mapping of settings")
    fields = dataclasses.fields(cls)
    known = {f.name for f in fields}
    extra = sorted(set(cfg) - known)
    if extra:
        what = getattr(cls, "SETTING", "setting")
        raise ConfigError(f"{prefix}.{extra[0]} is not a {what} (known: {', '.join(sorted(known))})")
    values = {}
    for f in fields:
        path = f"{prefix}.{f.name}"
        required = f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        rule = f.metadata.get("rule")
        if f.name in cfg and not (required and cfg[f.name] is None and not isinstance(rule, Maybe)):
            values[f.name] = check_value(path, cfg[f.name], rule, f.metadata.get("unit", ""), cls)
        elif required:
            raise ConfigError(f"{path} is missing")
        elif f.default is not dataclasses.MISSING and f.default is not None:
            values[f.name] = check_value(path, f.default, rule, f.metadata.get("unit", ""), cls)  # defaults obey their rules
    spec = cls(**values)
    check = getattr(spec, "check", None)
    if callable(check):
        check(prefix)
    return spec


def settings(spec: Any) -> Any:
    """A spec as plain data for a fingerprint: :func:`dataclasses.asdict`, but a field
    added in a later version (``field(added=...)``) is left out while it holds its default,
    so that the records written before it keep their fingerprints (and resume), and a field
    that cannot change a result (``field(fingerprinted=False)``) is left out always."""
    if isinstance(spec, tuple | list):
        return [settings(v) for v in spec]
    if not dataclasses.is_dataclass(spec):
        return spec
    out = {}
    for f in dataclasses.fields(spec):
        value = getattr(spec, f.name)
        if not f.metadata.get("fingerprinted", True):
            continue
        if f.metadata.get("added") and f.default is not dataclasses.MISSING and value == f.default:
            continue
        out[f.name] = settings(value)
    return out


def _as_plain(value: Any) -> Any:
    """A spec (or a tuple of specs) as the mappings it could be read from."""
    if dataclasses.is_dataclass(value):
        return {f.name: _as_plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple) and value and all(dataclasses.is_dataclass(v) for v in value):
        return [_as_plain(v) for v in value]
    return value


def invalid(prefix: str, spec: Any, key: str, why: str) -> ConfigError:
    """The error for field ``key`` of a spec whose value breaks a cross-field rule."""
    value = getattr(spec, key)
    return bad(f"{prefix}.{key}", value, why)
