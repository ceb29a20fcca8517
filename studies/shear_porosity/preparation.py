"""Preparation of the Jenike-cell packings of :mod:`studies.shear_porosity`, composed from
:mod:`micro.scenes.jenike_preparation` (the fill below jamming, the temporary law, the settling
and the switch to the real law with a fresh contact history) and
:func:`micro.scenes.preparation.search_mu_prep`: the study's lid stress SIGMA, stiffness number
KAPPA_S, target interior porosities TARGETS (or the state parameters PSI_STATES relative to the
law's critical state), the mu_prep grid MU_GRID and the tolerance POROSITY_TOLERANCE. The rules
are those of the study's docstring (:mod:`studies.shear_porosity.cli`, "Preparation",
"States" and "Porosity"); :mod:`studies.shear_band` prepares its packing with the same library
functions at the same SIGMA and KAPPA_S.

Loose states (targets looser than the non-adhesive temporary law reaches, in practice the
psi = +0.02 state): the adhesive route of :func:`prepare`. The cell is filled at
ADHESIVE_FILL (below the standard fill, so that the lid has room to build an open structure)
and split at 0.5 ADHESIVE_FILL / (1 - target), the mid-height of the packing the lid will make;
the law's own adhesion and plasticity stay on and only the friction is raised to mu_prep
(:func:`micro.scenes.jenike_preparation.consolidation_scene` with ``adhesive=True``), mu_prep
searched on ADHESIVE_MU_GRID; then the real law with a fresh history, as for every state.

With a law given (``--states psi``: each law its own preparation) every trial is read after
that switch, the real law relaxed at SIGMA, which is the packing that is sheared: an open
structure partly collapses there (2,000 Hooke + f0 discs: 0.258-0.264 at the end of the
adhesive consolidation, 0.221 after the switch in the one run sheared from it; non-adhesive
trials by up to 0.008 on 250 discs), so the porosity before the switch aimed the search at
the wrong packing. Without a law (``--states absolute``: one preparation shared by the laws)
the trials are read before it, as the documented runs were.
"""

from __future__ import annotations

from dataclasses import dataclass

from micro.contact import table1_preset
from micro.dem.engine import Engine
from micro.scenes.jenike_preparation import (FILL_AREA_FRACTION, cell_porosity,
                                             consolidation_cell, consolidation_scene, settle)
from micro.scenes.preparation import search_mu_prep
from studies.shear_porosity.analysis import interior_porosity

SIGMA = 3e3                       # Pa, the lid stress sigma_N
TARGETS = (0.16, 0.18, 0.20)      # 2D interior porosities of the original Figure 4
#: the state parameters psi = eps_int - eps_cs of ``--states psi``: dense of, at and loose of
#: the law's critical-state porosity eps_cs at SIGMA
PSI_STATES = (-0.02, 0.0, 0.02)
#: the adhesive route's fill area fraction and mu_prep grid (module docstring). Measured on 600
#: discs (seed 1, 3 kPa, mu = 0.5): Hooke + f0 from this fill at mu_prep = 2 reached eps_int
#: 0.225 (0.216 from the standard fill 0.74, 0.214 without adhesion at mu_prep = 1); the
#: kc = 8e8 N/m law 0.286 at mu_prep 0.5 and 1.0, far denser than its eps_cs (0.39). On 2,000
#: discs the grid (0.3, 1, 2) gave 0.258-0.264 at every point (seeds 1-4), too loose and never
#: bracketing a target; mu_prep = 0 (frictionless, adhesive) is the grid's dense end
ADHESIVE_FILL = 0.55
ADHESIVE_MU_GRID = (0.0, 0.3, 1.0, 2.0)
KAPPA_S = 1e3                     # stiffness number k1 / (sigma L_z) the laws are scaled to
MU_GRID = (0.0, 0.1, 0.3, 1.0)    # preparation friction coefficients searched
POROSITY_TOLERANCE = 0.005        # target met if |eps_int - target| <= this
#: refinement rounds of the mu_prep search: with the smooth ring walls the interior porosity
#: jumps from 0.168 to 0.187 between mu_prep 0.1 and 0.16 (seed 1, 250 discs), so one or two
#: interpolated trials missed 0.18 by 0.007-0.008
SEARCH_ROUNDS = 3
#: the contact friction coefficient of the laws (Table 1's; ``--friction`` changes it)
MU = 0.5


def study_cell(preset: str, particles: int, seed: int, inertial: float, mu: float = MU, *,
               fill: float = FILL_AREA_FRACTION, split: float = 0.5):
    """The study's Jenike cell (:func:`micro.scenes.jenike_preparation.consolidation_cell`)
    of the Table 1 law ``preset`` with the contact friction coefficient ``mu`` at SIGMA and
    KAPPA_S, filled at the area fraction ``fill`` and split at ``split`` of the filled height,
    named "jenike <preset>"."""
    return consolidation_cell(particles, model=table1_preset(preset, mu=mu), sigma=SIGMA,
                              seed=seed, inertial=inertial, kappa_s=KAPPA_S,
                              name=f"jenike {preset}", fill_area_fraction=fill,
                              split_fraction=split)


@dataclass(frozen=True)
class Trial:
    """One preparation consolidation: mu_prep, eps_int and eps_cell reached, steps used; the
    route (``adhesive``: the law's own adhesion on, module docstring) and the cell's fill area
    fraction and split fraction (the real law's cell is built the same way)."""

    mu_prep: float
    interior_porosity: float
    cell_porosity: float
    steps: int
    adhesive: bool = False
    fill_area_fraction: float = FILL_AREA_FRACTION
    split_fraction: float = 0.5


def prepare(particles: int, seed: int, inertial: float, targets=TARGETS, *,
            preset: str | None = None, mu: float = MU):
    """Temporary-law consolidations on the mu_prep grid (plus up to SEARCH_ROUNDS interpolated
    trials per target that the trials bracket but miss by more than POROSITY_TOLERANCE; the
    search is :func:`micro.scenes.preparation.search_mu_prep`). With ``preset`` (the law, of
    contact friction ``mu``) every trial is read after the switch to that law, and the targets
    looser than the loosest of those trials by more than POROSITY_TOLERANCE are searched again
    by the adhesive route (module docstring) on ADHESIVE_MU_GRID. Returns (trials, chosen) with
    chosen[target] = (Trial, state arrays before the switch) of the closest trial."""
    runs = {}

    def search(cell, grid, aims, adhesive, fill, split):
        def trial_at(mu_prep):
            engine = Engine(consolidation_scene(cell.scene, float(mu_prep), adhesive=adhesive))
            reading = settle(engine, cell)
            arrays, steps = engine.state.arrays(), engine.state.step
            if preset is not None:   # read after the switch to the real law (docstring)
                engine, _, reading = real_law_engine(
                    preset, Trial(mu_prep, 0.0, 0.0, 0, adhesive, fill, split), arrays,
                    particles, seed, inertial, mu)
            s = engine.state
            geometry = cell.geometry
            trial = Trial(float(mu_prep),
                          interior_porosity(s.position, s.radius, geometry, reading.lid_height),
                          float(cell_porosity(s.radius, geometry, reading.lid_height)), steps,
                          adhesive, fill, split)
            runs[(adhesive, trial.mu_prep)] = (trial, arrays)
            return trial.interior_porosity

        search_mu_prep(trial_at, grid, aims, POROSITY_TOLERANCE, rounds=SEARCH_ROUNDS)

    search(study_cell("hooke", particles, seed, inertial), MU_GRID, targets, False,
           FILL_AREA_FRACTION, 0.5)
    loosest = max(trial.interior_porosity for trial, _ in runs.values())
    loose = [target for target in targets if target > loosest + POROSITY_TOLERANCE]
    if preset is not None and loose:
        fill, split = ADHESIVE_FILL, 0.5 * ADHESIVE_FILL / (1.0 - max(loose))
        search(study_cell(preset, particles, seed, inertial, mu, fill=fill, split=split),
               ADHESIVE_MU_GRID, loose, True, fill, split)
    chosen = {target: min(runs.values(), key=lambda entry: abs(entry[0].interior_porosity
                                                               - target))
              for target in targets}
    return sorted((t for t, _ in runs.values()), key=lambda t: (t.adhesive, t.mu_prep)), chosen


def real_law_engine(preset: str, trial: Trial, arrays: dict, particles: int, seed: int,
                    inertial: float, mu: float = MU):
    """The state ``arrays`` prepared by ``trial`` under the real law of ``preset`` (contact
    friction ``mu``) in the trial's cell, with a fresh contact history
    (:meth:`Engine.from_arrays <micro.dem.engine.Engine.from_arrays>`, ``history="reset"``:
    delta_max = 0, the time step of the real law), relaxed at SIGMA. Returns (engine, geometry,
    reading)."""
    cell = study_cell(preset, particles, seed, inertial, mu, fill=trial.fill_area_fraction,
                      split=trial.split_fraction)
    engine = Engine.from_arrays(cell.scene, arrays, history="reset")
    return engine, cell.geometry, settle(engine, cell)
