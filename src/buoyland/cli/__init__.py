"""The ``buoyland`` command: one module per command group.

Every bad input (a config file, a command-line value) is reported with the field and the
rule it broke, on standard error, with exit status 2, and nothing is written.
"""

import sys  # noqa: F401 - the tests patch sys.stderr and time through this module
import time  # noqa: F401

from . import (  # noqa: F401 - register
    analysis,
    campaign,
    config,
    envelope,
    flight,
    heave,
    inertia,
    setup,
    tune,
    vision,
)
from ._common import _Progress  # noqa: F401
from ._main import main

__all__ = ["main"]
