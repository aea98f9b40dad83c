"""The autoland mission (chapter 2). So far: the search-mode geometry; the mode logic is to come."""

from .search import search_altitude

__all__ = ["search_altitude"]
