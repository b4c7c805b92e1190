"""``python -m studies.compare``: the same as ``ankle-design compare``."""
import sys

from ..cli import main

sys.exit(main(["compare", *sys.argv[1:]]))
