"""``python -m dexkin``: the command line (see :mod:`dexkin.cli`)."""

from dexkin.cli import main

main()
