"""``python -m bezbeam``: the same as the ``bezbeam`` command."""

from bezbeam.cli import main

if __name__ == "__main__":  # not when a worker process (multiprocessing spawn) re-imports it
    raise SystemExit(main())
