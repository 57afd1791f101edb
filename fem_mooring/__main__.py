"""``python -m fem_mooring`` is the ``fem-mooring`` command."""

from .cli import main

# mpi4py.futures workers import the main module under another name: run only as __main__
if __name__ == "__main__":
    raise SystemExit(main())
