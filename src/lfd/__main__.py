"""``python -m lfd``: the same command line as ``lfd``."""

from lfd.cli import main

if __name__ == "__main__":
    main()
