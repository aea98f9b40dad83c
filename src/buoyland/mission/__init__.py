"""The autoland mission (chapter 2): search geometry; the mode logic is ``buoyland.sim.mission``."""

from .search import search_altitude

__all__ = ["search_altitude"]
