"""The critical-state porosity eps_cs of each law of :mod:`studies.shear_porosity` at its lid
stress, the reference of the state parameter psi = eps_int - eps_cs
(:func:`micro.scenes.critical_state.critical_state_porosity` on the stress-controlled periodic
cell: no walls, so the porosity is the bulk's).

Cell: CRITICAL_PARTICLES discs (quick: CRITICAL_PARTICLES_QUICK), the law scaled to the study's
kappa_s, the PI height servo at SIGMA, sheared at I = CRITICAL_INERTIAL, started from the
random fill at area fraction 0.82 (porosity 0.18) with its overlaps relaxed (the start does not
matter: dense and loose starts reach the same eps_cs,
tests/micro/scenes/test_critical_state.py). The rate is ten times the Jenike runs' I = 1e-3 to
afford the strain (a critical state of tau and height over CRITICAL_WINDOW, then 3 strain of
measurement): both are quasi-static (I <= 1e-2), where the steady friction measured no rate
effect (docs/results.md section 12). The periodic porosity is the bulk's; the Jenike runs'
interior porosity (2 d from the walls) is the one psi compares with it, the whole-cell porosity
includes the looser wall layers.
"""

from __future__ import annotations

from micro.contact import table1_preset
from micro.scenes.critical_state import CriticalPorosity, critical_state_porosity
from micro.scenes.periodic_shear import periodic_shear_cell
from studies.shear_porosity.preparation import KAPPA_S, MU, SIGMA

CRITICAL_PARTICLES = 2000
CRITICAL_PARTICLES_QUICK = 200
CRITICAL_INERTIAL = 1e-2
#: detection window and minimum strain: 2 strain. The cohesive kc = 8e8 N/m law's height
#: decorrelates slowly (200 discs: its porosity swings 0.30-0.38 between 0.5-strain means);
#: over 1 strain it left fewer than 5 independent blocks up to strain 6
CRITICAL_WINDOW = 2.0
CRITICAL_MAX_STRAIN = 10.0


def law_critical_porosity(preset: str, particles: int, seed: int,
                          mu: float = MU) -> CriticalPorosity:
    """eps_cs of the Table 1 law ``preset`` with the contact friction ``mu`` at SIGMA (module
    docstring)."""
    cell = periodic_shear_cell(table1_preset(preset, mu=mu), sigma=SIGMA, particles=particles,
                               seed=seed, kappa_s=KAPPA_S, inertial=CRITICAL_INERTIAL,
                               integral_gain=None)
    return critical_state_porosity(cell, cell.engine(), max_strain=CRITICAL_MAX_STRAIN,
                                   detection_window=CRITICAL_WINDOW,
                                   min_strain=CRITICAL_WINDOW)


def critical_summary(result: CriticalPorosity, particles: int) -> dict:
    """The JSON of one law's critical-state measurement."""
    return {"reached": result.reached, "eps_cs": result.porosity,
            "eps_cs_error": result.porosity_error, "eps_cs_ci": list(result.interval),
            "drift": result.drift, "blocks": result.blocks, "note": result.note,
            "start_porosity": result.start_porosity, "detected_strain": result.detected_strain,
            "reason": result.detection.reason, "particles": particles,
            "inertial_number": CRITICAL_INERTIAL}
