"""``python -m stuntman.cli``."""

from stuntman.cli import main

main()
