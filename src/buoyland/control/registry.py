"""The controllers and allocations by name, as the command line and campaigns know them."""

from __future__ import annotations

from typing import Any

from ..config import Config
from .allocation import LinearAllocation, NonlinearAllocation
from .backstepping import BacksteppingController, IncrementalBacksteppingController
from .hover import HoverLoopController, SupervisionAllocation
from .linear import LinearController

__all__ = ["CONTROLLERS", "ALLOCATORS", "make_controller", "make_allocation"]

#: name -> controller class (Section 7-3, 7-1-5, 7-2, 9-6)
CONTROLLERS: dict[str, type] = {
    "lin": LinearController,
    "bks": BacksteppingController,
    "ibks": IncrementalBacksteppingController,
    "hover": HoverLoopController,
}
#: name -> allocation class (Section 7-5-1, 7-5-2, Eq. 9-1)
ALLOCATORS: dict[str, type] = {
    "nonlinear": NonlinearAllocation,
    "linear": LinearAllocation,
    "supervision": SupervisionAllocation,
}


def make_controller(name: str, cfg: Config, n: int = 1) -> Any:
    """The controller called ``name`` for a batch of ``n`` vehicles.

    Parameters
    ----------
    name : str
        One of :data:`CONTROLLERS`.
    cfg : Config
        Parameter set (the controller reads only its nominal model).
    n : int
        Batch size.
    """
    try:
        return CONTROLLERS[name](cfg, n)
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}") from None


def make_allocation(cfg: Config, n: int = 1, controller: str = "lin") -> Any:
    """The allocation of ``cfg.controller.allocation``; ``auto`` takes the controller's own
    (the supervision matrix for the hover loop, nonlinear allocation otherwise).

    Parameters
    ----------
    cfg : Config
        Parameter set.
    n : int
        Batch size.
    controller : str
        Controller name, used by ``auto``.
    """
    name = cfg.controller.allocation
    if name == "auto":
        name = getattr(CONTROLLERS.get(controller), "preferred_allocation", "nonlinear")
    return ALLOCATORS[name].from_config(cfg, n)
