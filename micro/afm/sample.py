"""The shipped TiO2-like AFM pull-off sample: how it was made (it is synthetic).

``python -m micro.afm.sample`` rewrites ``micro/afm/data/tio2_pull_off.csv`` from the recipe
below (no options; exit statuses: ``docs/cli.md``); a test checks that the shipped file equals
the recipe's output.

Recipe: Luding law of Table 1, simulation 3 (k1 = 1e8, k2 = 2e8, kc = 8e8 N/m, so
kappa = 0.8) with f0 = 5 nN (the presets' constant adhesion); 24 preloads spaced
geometrically from 10 to 500 nN; the noise model of :mod:`micro.afm.data` with 15 % relative
and 0.5 nN absolute pull-off scatter and 3 % preload scatter; the noise model's standard
deviations written as the per-point uncertainties; seed 2005.
"""

from __future__ import annotations

import sys
from importlib import resources
from pathlib import Path

import numpy as np

from micro.afm.data import NoiseModel, PullOffData, synthetic_pull_off
from micro.afm.io import read_pull_off_csv, write_pull_off_csv
from micro.cli import CommandParser, run
from micro.contact.parameters import LudingParameters

TRUTH = LudingParameters(k1=1e8, k2=2e8, kc=8e8, f0=5e-9)
PRELOADS = np.geomspace(10e-9, 500e-9, 24)
NOISE = NoiseModel(relative=0.15, absolute=0.5e-9, preload_relative=0.03)
SEED = 2005
FILE_NAME = "tio2_pull_off.csv"
COMMENTS = (
    "SYNTHETIC TiO2-like AFM pull-off data (d = 3 um particles); not a measurement.",
    "Made by `python -m micro.afm.sample`: Luding law k1 = 1e8, k2 = 2e8, kc = 8e8 N/m, "
    "f0 = 5 nN (kappa = 0.8)",
    "24 preloads 10-500 nN (geometric); noise: 15 % relative + 0.5 nN absolute on the pull-off, "
    "3 % on the preload; seed 2005",
    "sigma columns: the noise model's standard deviations",
)


def make_sample() -> PullOffData:
    """The sample data, freshly generated from the recipe."""
    return synthetic_pull_off(TRUTH, PRELOADS, NOISE, seed=SEED, with_sigma=True)


def sample_path() -> Path:
    """Path of the shipped CSV inside the installed package."""
    return Path(str(resources.files("micro.afm") / "data" / FILE_NAME))


def load_sample() -> PullOffData:
    """Read the shipped sample (SI units)."""
    return read_pull_off_csv(sample_path())


def main(argv=None):
    CommandParser("python -m micro.afm.sample",
                  "Rewrite the shipped synthetic AFM pull-off sample "
                  f"micro/afm/data/{FILE_NAME} from its recipe (no options).").parse_args(argv)
    path = Path(__file__).with_name("data") / FILE_NAME
    write_pull_off_csv(path, make_sample(), unit="nN", comments=COMMENTS)
    print(path)


if __name__ == "__main__":
    sys.exit(run(main, "python -m micro.afm.sample"))
