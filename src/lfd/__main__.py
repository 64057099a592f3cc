"""``python -m lfd``: the same command line as ``lfd``."""

from lfd.cli import main

main()
