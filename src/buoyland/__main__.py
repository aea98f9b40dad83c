"""``python -m buoyland``: the ``buoyland`` command."""

from .cli import main

if __name__ == "__main__":
    main(prog_name="buoyland")
