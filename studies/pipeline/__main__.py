import sys

from studies.pipeline.cli import console

sys.exit(console())
