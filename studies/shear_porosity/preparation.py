"""Preparation of the Jenike-cell packings of :mod:`studies.shear_porosity`, composed from
:mod:`micro.scenes.jenike_preparation` (the fill below jamming, the temporary law, the settling
and the switch to the real law with a fresh contact history) and
:func:`micro.scenes.preparation.search_mu_prep`: the study's lid stress SIGMA, stiffness number
KAPPA_S, target interior porosities TARGETS, the mu_prep grid MU_GRID and the tolerance
POROSITY_TOLERANCE. The rules are those of the study's docstring
(:mod:`studies.shear_porosity.cli`, "Preparation" and "Porosity"); :mod:`studies.shear_band`
prepares its packing with the same library functions at the same SIGMA and KAPPA_S.
"""

from __future__ import annotations

from dataclasses import dataclass

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.scenes.jenike_preparation import (cell_porosity, consolidation_cell,
                                             consolidation_scene, settle)
from micro.scenes.preparation import search_mu_prep
from studies.shear_porosity.analysis import interior_porosity

SIGMA = 3e3                       # Pa, the lid stress sigma_N
TARGETS = (0.16, 0.18, 0.20)      # 2D interior porosities of the original Figure 4
KAPPA_S = 1e3                     # stiffness number k1 / (sigma L_z) the laws are scaled to
MU_GRID = (0.0, 0.1, 0.3, 1.0)    # preparation friction coefficients searched
POROSITY_TOLERANCE = 0.005        # target met if |eps_int - target| <= this
#: refinement rounds of the mu_prep search: with the smooth ring walls the interior porosity
#: jumps from 0.168 to 0.187 between mu_prep 0.1 and 0.16 (seed 1, 250 discs), so one or two
#: interpolated trials missed 0.18 by 0.007-0.008
SEARCH_ROUNDS = 3
#: the contact friction coefficient of the laws (Table 1's; ``--friction`` changes it)
MU = 0.5


def study_cell(preset: str, particles: int, seed: int, inertial: float, mu: float = MU):
    """The study's Jenike cell (:func:`micro.scenes.jenike_preparation.consolidation_cell`)
    of the Table 1 law ``preset`` with the contact friction coefficient ``mu`` at SIGMA and
    KAPPA_S, named "jenike <preset>"."""
    return consolidation_cell(particles, model=table1_preset(preset, mu=mu), sigma=SIGMA,
                              seed=seed, inertial=inertial, kappa_s=KAPPA_S,
                              name=f"jenike {preset}")


@dataclass(frozen=True)
class Trial:
    """One temporary-law consolidation: mu_prep, eps_int and eps_cell reached, steps used."""

    mu_prep: float
    interior_porosity: float
    cell_porosity: float
    steps: int


def prepare(particles: int, seed: int, inertial: float, targets=TARGETS):
    """Temporary-law consolidations on the mu_prep grid (plus up to SEARCH_ROUNDS interpolated
    trials per target that the trials bracket but miss by more than POROSITY_TOLERANCE; the
    search is
    :func:`micro.scenes.preparation.search_mu_prep`). Returns (trials, chosen)
    with chosen[target] = (Trial, state arrays) of the closest trial."""
    cell = study_cell("hooke", particles, seed, inertial)
    scene, geometry = cell.scene, cell.geometry
    runs = {}

    def trial_at(mu):
        engine = Engine(consolidation_scene(scene, float(mu)))
        reading = settle(engine, cell)
        s = engine.state
        trial = Trial(float(mu), interior_porosity(s.position, s.radius, geometry,
                                                   reading.lid_height),
                      float(cell_porosity(s.radius, geometry, reading.lid_height)), s.step)
        runs[trial.mu_prep] = (trial, s.arrays())
        return trial

    search_mu_prep(lambda mu: trial_at(mu).interior_porosity, MU_GRID, targets,
                   POROSITY_TOLERANCE, rounds=SEARCH_ROUNDS)
    chosen = {target: min(runs.values(), key=lambda entry: abs(entry[0].interior_porosity
                                                               - target))
              for target in targets}
    return sorted((t for t, _ in runs.values()), key=lambda t: t.mu_prep), chosen


def real_law_engine(preset: str, arrays: dict, particles: int, seed: int, inertial: float,
                    mu: float = MU):
    """The prepared state ``arrays`` under the real law of ``preset`` (contact friction
    ``mu``) with a fresh contact history (:meth:`Engine.from_arrays
    <micro.dem.engine.Engine.from_arrays>`, ``history="reset"``: delta_max = 0, the time step
    of the real law), relaxed at SIGMA. Returns (engine, geometry, reading)."""
    cell = study_cell(preset, particles, seed, inertial, mu)
    engine = Engine.from_arrays(cell.scene, arrays, history="reset")
    return engine, cell.geometry, settle(engine, cell)
