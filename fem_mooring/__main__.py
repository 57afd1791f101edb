"""``python -m fem_mooring`` is the ``fem-mooring`` command."""

from .cli import main

raise SystemExit(main())
