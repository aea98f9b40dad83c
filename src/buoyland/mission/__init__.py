"""The autoland mission (chapter 2): the scenario, its compiled mode logic, search geometry."""

from .search import search_altitude

__all__ = ["search_altitude"]
