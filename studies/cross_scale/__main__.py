import sys

from micro.cli import run
from studies.cross_scale.cli import main

sys.exit(run(main, "python -m studies.cross_scale"))
