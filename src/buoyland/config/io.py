"""TOML in and out, with validation at the boundary.

Every problem is reported as a :class:`~buoyland.config.schema.ConfigError` that names the
dotted field (``vehicle.mass``) and the rule it broke: an unknown key, a wrong type, or an
impossible value.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from pathlib import Path
from typing import Any, TypeVar

import tomli_w

from .schema import Config, ConfigError

__all__ = ["from_dict", "to_dict", "load_config", "save_config", "dumps", "with_overrides"]

T = TypeVar("T")


def _type_name(tp: Any) -> str:
    return getattr(tp, "__name__", str(tp))


def _convert(tp: Any, value: Any, path: str, base: Any = None) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if not isinstance(value, dict):
            raise ConfigError(path, f"must be a table, got {type(value).__name__}")
        return from_dict(tp, value, path + ".", base)  # type: ignore[arg-type]
    if origin is tuple:
        (item_tp, _ellipsis) = typing.get_args(tp)
        if not isinstance(value, list | tuple):
            raise ConfigError(path, f"must be an array, got {type(value).__name__}")
        return tuple(_convert(item_tp, v, f"{path}[{i}]") for i, v in enumerate(value))
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(path, f"must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(path, f"must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(path, f"must be a number, got {value!r}")
        if not math.isfinite(float(value)):
            raise ConfigError(path, f"must be a finite number, got {value!r}")
        return float(value)
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(path, f"must be a string, got {value!r}")
        return value
    raise TypeError(f"unsupported field type {_type_name(tp)} at {path}")  # pragma: no cover


def _field_default(f: dataclasses.Field) -> Any:
    """A field's default value (its factory called), or None when it has none."""
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return None


_FILTER = ("retired: the navigation filter's parts are chosen together by name, "
           "estimation.filter = 'thesis' | 'error-state' (docs/design.md, 'Consistency of "
           "the filters')")  # fmt: skip
#: keys of earlier versions, each refused with what replaces it
RETIRED = {
    f"estimation.{k}": _FILTER
    for k in ("camera_attitude_model", "gps_error_model", "heading_error_model",
              "camera_fix_linearisation", "accelerometer_integration", "rate_integration",
              "velocity_rate_noise")
}  # fmt: skip
RETIRED.update({
    f"mission.{k}": ("retired: the deck model and the landing rule are one choice, "
                     "mission.deck_strategy = 'thesis' | 'ar' | 'components' | 'lull'")
    for k in ("heave_model", "landing_rule")
})


def from_dict(cls: type[T], data: dict[str, Any], prefix: str = "", base: Any = None) -> T:
    """Build the dataclass ``cls`` from a plain dict, checking keys, types and rules.

    Parameters
    ----------
    cls : type
        A dataclass of :mod:`buoyland.config.schema`.
    data : dict
        Nested plain values, as read from TOML. Missing keys take their defaults: those of
        ``base`` when given, else each field's own default, so a table that sets one key
        of a sensor (``[sensors.camera] noise_std = 0.001``) keeps that sensor's other
        defaults (its 10 Hz), not the bare ``SensorSpec``'s.
    prefix : str
        Dotted path of ``data`` inside the whole config, used in error messages.
    base : dataclass instance, optional
        The values the keys not in ``data`` keep.

    Returns
    -------
    object
        A validated instance of ``cls``.

    Raises
    ------
    ConfigError
        Naming the first offending field and its rule.
    """
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)  # type: ignore[arg-type]
              if not f.metadata.get("internal")}  # fmt: skip
    for key in data:
        if f"{prefix}{key}" in RETIRED:
            raise ConfigError(f"{prefix}{key}", RETIRED[f"{prefix}{key}"])
        if key not in fields:
            known = ", ".join(sorted(fields))
            raise ConfigError(f"{prefix}{key}", f"unknown key (known keys here: {known})")
    kwargs = {}
    for name, value in data.items():
        path = f"{prefix}{name}"
        inner = getattr(base, name) if base is not None else _field_default(fields[name])
        converted = _convert(hints[name], value, path, inner)
        rule = fields[name].metadata.get("rule")
        if rule is not None:
            rule.check(path, float(converted))
        choices = fields[name].metadata.get("choices")
        if choices is not None and converted not in choices:
            raise ConfigError(path, f"must be one of {', '.join(choices)}, got {converted!r}")
        kwargs[name] = converted
    try:
        if base is not None:
            return dataclasses.replace(base, **kwargs)
        return cls(**kwargs)
    except ConfigError as exc:  # a rule checked in __post_init__ without the prefix
        raise ConfigError(prefix + exc.field, exc.message) from None


def to_dict(obj: Any) -> dict[str, Any]:
    """The plain nested dict of a config dataclass (TOML-ready)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        if f.metadata.get("internal"):
            continue
        value = getattr(obj, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = to_dict(value)
        elif isinstance(value, tuple):
            out[f.name] = [to_dict(v) for v in value]
        else:
            out[f.name] = value
    return out


def dumps(cfg: Config) -> str:
    """The TOML text of a config."""
    return tomli_w.dumps(to_dict(cfg))


def dumps_commented(cfg: Config) -> str:
    """The TOML text of a config with each section's description and each value's unit,
    meaning and admissible range as comments (``buoyland config show``); it reads back to
    the same config (:func:`load_config`), comments ignored."""
    lines: list[str] = []

    def value_text(v: Any) -> str:
        return tomli_w.dumps({"v": v}).split("=", 1)[1].strip()

    def section(obj: Any, name: str, header: str) -> None:
        doc = (type(obj).__doc__ or "").strip().split("\n")[0]
        nested = []
        if name:
            lines.extend(["", f"# {doc}" if doc else "", header])
        for f in dataclasses.fields(obj):
            if f.metadata.get("internal"):
                continue
            v = getattr(obj, f.name)
            if dataclasses.is_dataclass(v):
                nested.append((v, f"{name}.{f.name}" if name else f.name))
                continue
            if isinstance(v, tuple) and v and dataclasses.is_dataclass(v[0]):
                nested.extend((w, f"{name}.{f.name}", True) for w in v)  # type: ignore[misc]
                continue
            meta = f.metadata
            note = "; ".join(x for x in (meta.get("unit", ""), meta.get("doc", "")) if x)
            rule = meta.get("rule")
            if rule is not None:
                bounds = [f"{op} {getattr(rule, k):g}" for k, op in
                          (("gt", ">"), ("ge", ">="), ("lt", "<"), ("le", "<=")) if
                          getattr(rule, k) is not None]  # fmt: skip
                if bounds:
                    note += f" ({', '.join(bounds)})"
            if "choices" in meta:
                note += f" (one of {', '.join(meta['choices'])})"
            if "tune" in meta:  # what `buoyland tune` searches, and for which controllers
                t = meta["tune"]
                along = f", with {', '.join(t.moves_with)}" if t.moves_with else ""
                note += f" (tune: {t.low:g}..{t.high:g}, {'/'.join(t.controllers)}{along})"
            text = f"{f.name} = {value_text(to_dict(v) if dataclasses.is_dataclass(v) else v)}"
            lines.append(f"{text}  # {note}" if note else text)
        for item in nested:
            if len(item) == 3:
                section(item[0], item[1], f"[[{item[1]}]]")
            else:
                section(item[0], item[1], f"[{item[1]}]")

    section(cfg, "", "")
    return "\n".join(line for i, line in enumerate(lines) if line or i).lstrip("\n") + "\n"


def load_config(path: str | Path | None) -> Config:
    """Read a TOML config file; ``None`` gives the defaults.

    Raises
    ------
    ConfigError
        For an unreadable file, invalid TOML, or any field that breaks its rule. The field
        path starts with the file name.
    """
    if path is None:
        return Config()
    from ..core.files import InputFileError, read_toml

    p = Path(path)
    try:
        data = read_toml(p)
    except InputFileError as exc:
        raise ConfigError(exc.path, exc.message) from None
    try:
        cfg = from_dict(Config, data, base=_preset_base(data))
    except ConfigError as exc:
        raise ConfigError(f"{p}: {exc.field}", exc.message) from None
    return dataclasses.replace(cfg, given=frozenset(_keys(data)) - {"preset"})


def _keys(data: dict[str, Any], prefix: str = "") -> list[str]:
    """The dotted keys of a nested dict (a list of tables counts as its own key)."""
    out = []
    for k, v in data.items():
        if isinstance(v, dict):
            out += _keys(v, f"{prefix}{k}.")
        else:
            out.append(f"{prefix}{k}")
    return out


def _preset_base(data: dict[str, Any]) -> Config | None:
    """The preset a file names (``preset = "sea"``): the values its own keys override."""
    from .presets import PRESET_VALUES, preset_config

    name = data.get("preset", "world")
    if name == "world":
        return None
    if name not in PRESET_VALUES:
        raise ConfigError("preset", f"must be one of world, {', '.join(PRESET_VALUES)}, "
                                    f"got {name!r}")  # fmt: skip
    return preset_config(name)


def save_config(cfg: Config, path: str | Path) -> None:
    """Write a config as TOML."""
    Path(path).write_text(dumps(cfg), encoding="utf-8")


def with_overrides(cfg: Config, overrides: dict[str, Any]) -> Config:
    """A copy of ``cfg`` with dotted-path overrides, validated like a file.

    >>> with_overrides(Config(), {"uncertainty.mass": 1.25}).uncertainty.mass
    1.25
    """
    data = to_dict(cfg)
    for dotted, value in overrides.items():
        node = data
        parts = dotted.split(".")
        for part in parts[:-1]:
            if part not in node or not isinstance(node[part], dict):
                raise ConfigError(dotted, "unknown section")
            node = node[part]
        if dotted in RETIRED:
            raise ConfigError(dotted, RETIRED[dotted])
        if parts[-1] not in node:
            raise ConfigError(dotted, "unknown key")
        node[parts[-1]] = value
    return dataclasses.replace(from_dict(Config, data), given=cfg.given | set(overrides))
