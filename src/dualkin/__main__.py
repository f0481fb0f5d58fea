"""``python -m dualkin``: the same as the ``dualkin`` command."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
