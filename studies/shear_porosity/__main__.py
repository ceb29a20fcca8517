import sys

from micro.cli import run
from studies.shear_porosity.cli import main

sys.exit(run(main, "python -m studies.shear_porosity"))
