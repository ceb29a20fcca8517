"""Packing preparation to a target 2D porosity at a target normal stress (docs/physics.md section 8).

Rule (reproducible from a seed): a random disc gas (area fraction ``start_area_fraction``,
overlaps removed) is consolidated uniaxially in the stress-controlled periodic cell (Lees-
Edwards height servo, no shear) at sigma with a *temporary* friction coefficient mu_prep:
frictionless consolidation gives the densest random packing, high friction a loose one. mu_prep
is found by a grid search over ``grid`` values in [0, mu_max] (the porosity grows with mu_prep
on average, but not monotonically in small cells: 100 discs gave 0.166, 0.173, 0.192, 0.199,
0.196, 0.194, 0.212 at mu_prep = 0, 0.2, 0.4, 0.6, 0.8, 0.9, 1), the closest trial taken, and
refined once by linear interpolation between the grid neighbours that bracket the target;
then the real contact law is restored and the packing relaxed at sigma. The porosity reached and
the coordination number are reported; a target outside what mu_prep in [0, mu_max] reaches is a
clear error that names the reachable range.

2D porosity eps = 1 - sum(pi r^2) / (L_x L_y) (docs/physics.md section 2).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from micro.contact.parameters import ContactModel
from micro.dem.engine import Engine
from micro.scenes.periodic_shear import ShearCell, periodic_shear_cell, with_normal_stress
from micro.validation import ParameterError, in_range


@dataclass(frozen=True)
class PreparedPacking:
    """A consolidated packing: the engine (at rest, at sigma, real contact law), the porosity
    and coordination reached, the preparation friction used and the consolidation trials
    (mu_prep, porosity) of the search."""

    engine: Engine
    cell: ShearCell
    porosity: float
    coordination: float
    mu_prep: float
    trials: tuple[tuple[float, float], ...]


def porosity_of(engine: Engine) -> float:
    """eps = 1 - sum(pi r^2) / (L_x L_y) of a periodic cell [-]."""
    state = engine.state
    lx, ly = state.box_length
    return 1.0 - float(np.pi * np.sum(state.radius**2)) / float(lx * ly)


def _trial_consolidation(cell: ShearCell, mu: float, contact_times: float) -> Engine:
    contact = cell.scene.contact
    friction = contact.friction
    temporary = dataclasses.replace(contact, friction=dataclasses.replace(friction, mu_s=mu,
                                                                          mu_d=mu))
    engine = with_normal_stress(Engine(cell.scene), cell.sigma, 0.0, temporary)
    engine.advance(int(contact_times * cell.scene.steps_per_contact))
    return engine


def search_mu_prep(reached, grid, targets, tolerance: float,
                   rounds: int = 1) -> list[tuple[float, float]]:
    """The mu_prep search of the module doc, written once: ``reached(mu) -> porosity`` runs one
    temporary-law consolidation at the preparation friction mu (any cell and any porosity
    measure; the caller keeps what else it needs from the trial, e.g. the engine).

    ``reached`` is called at every mu of ``grid`` (in that order), then once per target of
    ``targets`` (in that order) whose closest trial so far misses it by more than
    ``tolerance``: at mu_a + w (mu_b - mu_a), w = (target - eps_a) / (eps_b - eps_a), between
    the neighbours (in mu, over the trials so far: earlier refinements included) of the
    closest trial that bracket the target; no trial if none bracket it (the target lies
    outside the reached range, or the closest trial is a local extremum). ``rounds`` > 1
    repeats that pass over the targets (each round refines between the brackets of all trials
    so far). Returns the trials (mu, porosity) in the order run; the caller picks the closest
    one per target.
    """
    trials = []

    def run(mu):
        mu = float(mu)
        trials.append((mu, float(reached(mu))))

    for mu in grid:
        run(mu)
    for _ in range(int(rounds)):
        for target in targets:
            ordered = sorted(trials, key=lambda trial: trial[0])
            mus = np.array([m for m, _ in ordered])
            values = np.array([v for _, v in ordered])
            best = int(np.argmin(np.abs(values - target)))
            if abs(values[best] - target) <= tolerance:
                continue
            for a, b in ((best - 1, best), (best, best + 1)):
                if (0 <= a and b < len(values)
                        and (values[a] - target) * (values[b] - target) < 0):
                    weight = (target - values[a]) / (values[b] - values[a])
                    run(mus[a] + weight * (mus[b] - mus[a]))
                    break
    return trials


def prepare_packing(model: ContactModel, *, sigma: float, porosity: float,
                    particles: int = 200, seed: int = 0, tolerance: float = 0.005,
                    mu_max: float = 1.0, start_area_fraction: float = 0.7,
                    consolidation_contacts: float = 400.0, relaxation_contacts: float = 200.0,
                    grid: int = 11, **cell_options) -> PreparedPacking:
    """Consolidate ``particles`` discs at ``sigma`` [Pa] to the 2D ``porosity`` [-] within
    ``tolerance`` (module doc for the rule); ``cell_options`` go to periodic_shear_cell.

    ``model`` must have friction (FrictionParameters); its real coefficients are restored
    after the preparation.
    """
    if model.friction is None:
        raise ParameterError("model.friction", None,
                             "FrictionParameters (the preparation varies the friction)")
    in_range("porosity", porosity, 0.05, 0.5)
    in_range("mu_max", mu_max, 0.0, 10.0, low_open=True)
    cell = periodic_shear_cell(model, sigma=sigma, particles=particles, seed=seed,
                               area_fraction=start_area_fraction, **cell_options)
    engines = {}

    def reached(mu):
        engine = _trial_consolidation(cell, mu, consolidation_contacts)
        engines[mu] = engine
        return porosity_of(engine)

    trials = search_mu_prep(reached, np.linspace(0.0, mu_max, int(grid)), (porosity,), tolerance)
    values = np.array([v for _, v in trials])
    if not values.min() - tolerance <= porosity <= values.max() + tolerance:
        # out of range: no grid neighbours bracket the target, so the search ran the grid only
        raise ParameterError(
            "porosity", porosity,
            f"in the reachable range [{values.min():.4f}, {values.max():.4f}] at sigma = "
            f"{sigma:g} Pa (frictionless to mu_prep = {mu_max:g} consolidation of {particles} "
            f"discs); a looser packing needs adhesion or a larger mu_max")
    mu, value = min(trials, key=lambda trial: abs(trial[1] - porosity))
    if abs(value - porosity) > tolerance:
        raise ParameterError("porosity", porosity,
                             f"reachable within tolerance {tolerance:g} (closest: {value:.4f} at "
                             f"mu_prep = {mu:.3g}; trials {trials}); refine the grid or raise "
                             f"the tolerance")
    engine = engines[mu]
    relaxed = with_normal_stress(engine, sigma, 0.0, cell.scene.contact)
    relaxed.advance(int(relaxation_contacts * cell.scene.steps_per_contact))
    return PreparedPacking(relaxed, cell, porosity_of(relaxed), float(relaxed.coordination()),
                           float(mu), tuple(trials))

