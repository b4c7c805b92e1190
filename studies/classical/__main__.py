"""``python -m studies.classical``: the same as ``ankle-design classical``."""
import sys

from ..cli import main

sys.exit(main(["classical", *sys.argv[1:]]))
