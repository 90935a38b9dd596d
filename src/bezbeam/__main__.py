"""``python -m bezbeam``: the same as the ``bezbeam`` command."""

from bezbeam.cli import main

raise SystemExit(main())
