"""Analytic moments of inertia (Section 4-2-2): point masses and geometric shapes.

An airframe is a list of components, each a point mass, a solid cylinder, a slender rod or a
rectangular box, with its mass, dimensions and the position of its own centre of mass. The
centre of mass of the whole (Eq. 4-15) and its inertia tensor about axes through it
(Eq. 4-8..4-10, parallel-axis theorem) follow. Component inertias about their own centroid:

* cylinder (Eq. 4-12, corrected): ``M r^2 / 2`` about its axis (the reference prints
  ``M l^2 / 2``, see PARAMETERS.md), ``M r^2 / 4 + M l^2 / 12`` about a central diameter;
* slender rod (Eq. 4-13): ``M l^2 / 12`` perpendicular to its length, 0 along it;
* box (Eq. 4-14): ``M (a^2 + b^2) / 12`` about the axis normal to the a-b face, and likewise;
* point mass: 0.

Components are read from TOML (``[[component]]`` tables; see ``data/appendix_a2.toml``).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "Component",
    "MassProperties",
    "InertiaInputError",
    "component_inertia",
    "mass_properties",
    "point_masses",
    "load_components",
    "appendix_a2",
    "KINDS",
]

KINDS = ("point", "cylinder", "rod", "box")
AXES = {"x": 0, "y": 1, "z": 2}


class InertiaInputError(ValueError):
    """A component file or experiment input broke a rule; the message names where."""


@dataclass(frozen=True)
class Component:
    """One part of an airframe.

    Parameters
    ----------
    name : str
        Label.
    kind : str
        ``point``, ``cylinder``, ``rod`` or ``box``.
    mass : float
        Mass (kg), > 0.
    position : tuple of float
        Its centre of mass (m) in the build frame.
    radius, length : float
        Cylinder radius and length, rod length (m).
    axis : str
        Axis of a cylinder or rod: ``x``, ``y`` or ``z``.
    size : tuple of float
        Box edges along x, y, z (m).
    """

    name: str
    kind: str
    mass: float
    position: tuple[float, float, float]
    radius: float = 0.0
    length: float = 0.0
    axis: str = "z"
    size: tuple[float, float, float] = (0.0, 0.0, 0.0)


def component_inertia(c: Component) -> np.ndarray:
    """Diagonal inertia (kg m^2) of one component about axes through its own centre of mass,
    aligned with the build frame (Eq. 4-12..4-14)."""
    m = c.mass
    if c.kind == "point":
        return np.zeros(3)
    if c.kind == "cylinder":
        central_axis = 0.5 * m * c.radius**2  # Eq. 4-12 corrected: M r^2 / 2
        diameter = 0.25 * m * c.radius**2 + m * c.length**2 / 12.0
        out = np.full(3, diameter)
        out[AXES[c.axis]] = central_axis
        return out
    if c.kind == "rod":
        out = np.full(3, m * c.length**2 / 12.0)  # Eq. 4-13
        out[AXES[c.axis]] = 0.0
        return out
    if c.kind == "box":
        a, b, h = c.size
        return m / 12.0 * np.array([b * b + h * h, a * a + h * h, a * a + b * b])  # Eq. 4-14
    raise InertiaInputError(f"component {c.name!r}: unknown kind {c.kind!r}")


@dataclass(frozen=True)
class MassProperties:
    """Mass, centre of mass (m, build frame) and inertia tensor (kg m^2) about the centre of
    mass, axes parallel to the build frame."""

    mass: float
    center_of_mass: np.ndarray
    inertia: np.ndarray

    @property
    def principal(self) -> np.ndarray:
        """``[I_xx, I_yy, I_zz]``."""
        return np.diag(self.inertia).copy()


def mass_properties(components: list[Component]) -> MassProperties:
    """Eq. 4-15 (centre of mass) and Eq. 4-10 (parallel-axis sum) for an assembly.

    Parameters
    ----------
    components : list of Component
        The parts.
    """
    if not components:
        raise InertiaInputError("no components")
    masses = np.array([c.mass for c in components])
    pos = np.array([c.position for c in components], dtype=float)
    total = masses.sum()
    cm = (masses[:, None] * pos).sum(axis=0) / total
    tensor = np.zeros((3, 3))
    for c, r in zip(components, pos - cm, strict=True):
        tensor += np.diag(component_inertia(c))
        tensor += c.mass * (np.dot(r, r) * np.eye(3) - np.outer(r, r))  # parallel axis, Eq. 4-9
    return MassProperties(mass=float(total), center_of_mass=cm, inertia=tensor)


def point_masses(m_motor: float, l_arm: float) -> np.ndarray:
    """Eq. 4-11: ``[I_xx, I_yy, I_zz]`` of four point masses at ``l_arm`` (plus layout).

    Parameters
    ----------
    m_motor : float
        Mass of one motor (kg).
    l_arm : float
        Distance of each motor from the centre of mass (m).
    """
    return np.array([2 * m_motor * l_arm**2, 2 * m_motor * l_arm**2, 4 * m_motor * l_arm**2])


def _num(value: Any, where: str, rule: str = "positive") -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InertiaInputError(f"{where}: must be a number, got {value!r}")
    if rule == "positive" and not value > 0:
        raise InertiaInputError(f"{where}: must be > 0, got {value!r}")
    return float(value)


def _vec(value: Any, where: str, positive: bool = False) -> tuple[float, float, float]:
    if not isinstance(value, list) or len(value) != 3:
        raise InertiaInputError(f"{where}: must be an array of 3 numbers, got {value!r}")
    return tuple(
        _num(v, f"{where}[{i}]", "positive" if positive else "any") for i, v in enumerate(value)
    )  # type: ignore[return-value]


REQUIRED = {
    "point": ("mass", "position"),
    "cylinder": ("mass", "position", "radius", "length", "axis"),
    "rod": ("mass", "position", "length", "axis"),
    "box": ("mass", "position", "size"),
}


def load_components(path: str | Path) -> list[Component]:
    """Read ``[[component]]`` tables from a TOML file, checking every field.

    Raises
    ------
    InertiaInputError
        Naming the file, the component and the field.
    """
    from ..core.files import InputFileError, read_toml

    p = Path(path)
    try:
        data = read_toml(p)
    except InputFileError as exc:
        raise InertiaInputError(str(exc)) from None
    return components_from_dict(data, str(p))


def components_from_dict(data: dict[str, Any], source: str = "<dict>") -> list[Component]:
    """Components from a plain dict with a ``component`` list (as read from TOML)."""
    unknown = set(data) - {"component"}
    if unknown:
        raise InertiaInputError(
            f"{source}: unknown key {sorted(unknown)[0]!r} (only [[component]])"
        )
    items = data.get("component")
    if not isinstance(items, list) or not items:
        raise InertiaInputError(f"{source}: no [[component]] tables")
    out = []
    for i, item in enumerate(items):
        where = f"{source}: component[{i}]"
        if not isinstance(item, dict):
            raise InertiaInputError(f"{where}: must be a table")
        kind = item.get("kind")
        if kind not in KINDS:
            raise InertiaInputError(
                f"{where}.kind: must be one of {', '.join(KINDS)}, got {kind!r}"
            )
        allowed = set(REQUIRED[kind]) | {"name", "kind"}
        for key in item:
            if key not in allowed:
                raise InertiaInputError(
                    f"{where}.{key}: not a field of a {kind} (fields: {', '.join(sorted(allowed))})"
                )
        for key in REQUIRED[kind]:
            if key not in item:
                raise InertiaInputError(
                    f"{where}.{key}: missing (a {kind} needs {', '.join(REQUIRED[kind])})"
                )
        kw: dict[str, Any] = {
            "name": str(item.get("name", f"{kind} {i}")),
            "kind": kind,
            "mass": _num(item["mass"], f"{where}.mass"),
            "position": _vec(item["position"], f"{where}.position"),
        }
        if "radius" in item:
            kw["radius"] = _num(item["radius"], f"{where}.radius")
        if "length" in item:
            kw["length"] = _num(item["length"], f"{where}.length")
        if "axis" in item:
            if item["axis"] not in AXES:
                raise InertiaInputError(f"{where}.axis: must be x, y or z, got {item['axis']!r}")
            kw["axis"] = item["axis"]
        if "size" in item:
            kw["size"] = _vec(item["size"], f"{where}.size", positive=True)
        out.append(Component(**kw))
    return out


def appendix_a2() -> list[Component]:
    """The components of Appendix A-2 (the shipped example file)."""
    text = resources.files("buoyland.inertia").joinpath("data/appendix_a2.toml").read_text("utf-8")
    return components_from_dict(tomllib.loads(text), "appendix_a2.toml")
