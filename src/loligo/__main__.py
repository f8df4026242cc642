"""``python -m loligo``: the same as the ``loligo`` command."""

from loligo.cli.main import main

main()
