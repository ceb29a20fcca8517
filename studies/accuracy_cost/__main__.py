import sys

from micro.cli import run
from studies.accuracy_cost.cli import main

sys.exit(run(main, "python -m studies.accuracy_cost"))
