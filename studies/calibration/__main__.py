import sys

from micro.cli import run
from studies.calibration.cli import main

sys.exit(run(main, "python -m studies.calibration"))
