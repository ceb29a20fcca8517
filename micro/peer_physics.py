"""The same sheared packing in LAMMPS and in this engine: P, mu_eff and Z, under both conventions.

    python -m micro.peer_physics [--particles 500] [--seeds 6] [--inertial-number 1e-2]
                                 [--strain 1.0] [--discard 0.3] [--samples 100]

The state: the shear tests' stress-controlled periodic cell of the kc = 8e8 law at 3 kPa
(``micro.bench``'s sheared-cohesive workload, its 2,000-step warm-up), turned into the physics
LAMMPS ``gran/hooke/history`` has (:func:`micro.bench.hooke_equivalent`: linear spring k1,
Coulomb friction with tangential history, rotation, dashpots; Lees-Edwards shear at fixed
volume, at the rate of the inertial number ``--inertial-number`` at 3 kPa, faster than the
shear tests' 1e-3 so that a run reaches the steady state). The common start
(:func:`start_arrays`): no tangential springs (a LAMMPS data file carries none), the streaming
velocity re-profiled to the new rate, and each run's first forces computed from this state
under its own law (:meth:`micro.dem.engine.Engine.setup_forces`, as LAMMPS' setup does). From
it three runs to the shear strain ``--strain``, the first ``--discard`` of it dropped and the
rest sampled ``--samples`` times:

* ``lammps``: LAMMPS itself (``fix deform xy erate``, ``remap v``; the Lees-Edwards offset as
  the initial tilt, one step ahead: :func:`lammps_series`), with gamma_n, gamma_t per unit
  mass from the restitutions at the median mass (:func:`micro.bench.lammps_dashpots`);
* ``lammps_conventions``: this engine set to LAMMPS' conventions
  (:meth:`micro.contact.conventions.Conventions.lammps`: the same gamma_n, gamma_t per unit
  mass, Coulomb limit mu |F_n|, lever arm r);
* ``toolkit_conventions``: this engine with its own (dashpots 2 zeta sqrt(m_eff k) per pair,
  limit mu f_hys, lever arm r - delta/2).

Each run's P = (sigma_xx + sigma_yy) / 2 [Pa] (LAMMPS' virial pressure divided by L_z),
mu_eff = |sigma_xy| / P and Z (contacts per particle) are time means over the kept strain.
The trajectories are chaotic (they part within a few thousand steps) and at fixed volume P
wanders by +-20 % over tenths of strain, so one packing's time means do not compare: the runs
are repeated on ``--seeds`` independent packings, each quantity is reported as the mean over
the packings with a 95 % t interval, and the differences to LAMMPS as paired relative
differences (per packing, this engine / LAMMPS - 1) with theirs. On the first packing the
first 1,000 steps are also compared step by step (:func:`early_agreement`): the same arithmetic
agrees to round-off before chaos parts the runs. Prints a table and, as the
last line, a JSON object; without LAMMPS (``lmp`` on the PATH) the LAMMPS runs are skipped and
the toolkit's conventions are compared with LAMMPS' in this engine.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import subprocess
import sys
import tempfile

import numpy as np

from micro.cli import CommandParser, integer, real, run
from micro.contact import ContactModel, Conventions
from micro.dem.engine import Engine
from micro.dem.lammps import write_lammps_data
from micro.dem.layout import BoxEntry
from micro.dem.state import State

QUANTITIES = ("pressure", "mu_eff", "coordination")
RUNS = ("lammps", "lammps_conventions", "toolkit_conventions")
#: steps of the step-by-step comparison on the first packing (:func:`early_agreement`)
EARLY_STEPS = 1000


def time_means(series: dict) -> dict:
    """{quantity: time mean} of sampled ``sxx``, ``syy``, ``sxy`` [Pa] and ``z``: P =
    (sigma_xx + sigma_yy) / 2, mu_eff = |sigma_xy| / P, Z."""
    p = 0.5 * (np.asarray(series["sxx"]) + np.asarray(series["syy"]))
    return {"pressure": float(p.mean()),
            "mu_eff": float(np.mean(np.abs(series["sxy"]) / p)),
            "coordination": float(np.mean(series["z"]))}


def interval(values, level: float = 0.95) -> tuple[float, float]:
    """Mean of per-packing values and the half-width of its Student-t interval (``level``)
    over the packings (t_{K-1}; the packings are independent samples)."""
    from scipy.stats import t
    values = np.asarray(values, dtype=float)
    k = values.size
    half = float(t.ppf(0.5 + level / 2, k - 1) * values.std(ddof=1) / np.sqrt(k))
    return float(values.mean()), half


def engine_series(engine: Engine, steps: int, discard: int, sample_every: int) -> dict:
    """Stress components and Z every ``sample_every`` steps after ``discard`` steps."""
    engine.run(discard, sample_every=sample_every)
    rows = engine.run(steps - discard, sample_every=sample_every)
    return {"sxx": [r["stress_xx"] for r in rows], "syy": [r["stress_yy"] for r in rows],
            "sxy": [r["stress_yx"] for r in rows], "z": [r["coordination"] for r in rows]}


def with_lammps_conventions(engine: Engine) -> Engine:
    """An engine on the same state whose contacts follow LAMMPS' conventions, with the dashpots
    LAMMPS is given (:func:`micro.bench.lammps_dashpots`)."""
    from micro.bench import lammps_dashpots
    scene = engine.scene
    gamma_n, gamma_t = lammps_dashpots(scene)
    contact = scene.kernel_contact
    model = ContactModel(dataclasses.replace(contact.normal, restitution=1.0),
                         dataclasses.replace(contact.friction, restitution=1.0), None,
                         Conventions.lammps(gamma_n, gamma_t))
    return Engine.from_arrays(scene.replace(contact=model, dt=scene.dt), engine.state.arrays())


def lammps_series(engine: Engine, steps: int, discard: int, sample_every: int) -> dict | None:
    """LAMMPS ``gran/hooke/history`` from the state of ``engine`` (a Hooke-equivalent engine):
    the virial pressure tensor (per unit thickness, divided here by L_z) and the mean
    ``contact/atom`` count every ``sample_every`` steps after ``discard``. None without
    LAMMPS."""
    from micro.bench import lammps_dashpots, lammps_executable
    exe = lammps_executable()
    if exe is None:
        return None
    scene = engine.scene
    model = scene.kernel_contact
    gamma_n, gamma_t = lammps_dashpots(scene)
    template = open(os.path.join(os.path.dirname(__file__), "dem", "physics_lammps.in")).read()
    # fix deform changes the box at the end of a step, so LAMMPS' step-n forces see the tilt of
    # step n - 1 while this engine's see the offset of step n: the data file's tilt is one
    # step's image travel ahead, so that both codes' images coincide at every force
    # evaluation (without it P differs by 2e-4 from the first step on, 200 discs)
    ahead = State.from_arrays(scene, engine.state.arrays())
    ahead.box[BoxEntry.LE_OFFSET] = np.mod(
        ahead.box[BoxEntry.LE_OFFSET] + ahead.box[BoxEntry.LE_VELOCITY] * scene.dt,
        ahead.box[BoxEntry.L_X])
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "state.data")
        write_lammps_data(data, scene, ahead, title="micro.peer_physics state")
        text = template.format(
            data=data, area_density=scene.particles.density * scene.particles.thickness,
            kn=model.normal.k1, kt=model.friction.k_t, gamman=gamma_n, gammat=gamma_t,
            mu=model.friction.mu_s, skin=scene.skin, rate=scene.lees_edwards.shear_rate,
            dt=scene.dt, every=sample_every, steps=steps)
        inp = os.path.join(tmp, "in.physics")
        with open(inp, "w") as f:
            f.write(text)
        out = subprocess.run([exe, "-in", inp, "-log", "none"], capture_output=True, text=True,
                             env=dict(os.environ, OMP_NUM_THREADS="1"), cwd=tmp)
    table = re.split(r"\n\s*Step\s+c_p\[1\]", out.stdout)
    if out.returncode != 0 or len(table) < 2:
        raise RuntimeError("LAMMPS failed:\n" + out.stdout[-3000:] + out.stderr[-2000:])
    rows = []
    for line in table[1].splitlines()[1:]:
        fields = line.split()
        if len(fields) != 5 or not re.fullmatch(r"\d+", fields[0]):
            break
        rows.append([float(v) for v in fields])
    rows = np.array(rows)
    rows = rows[rows[:, 0] > discard]          # the samples after the dropped steps
    lz = scene.particles.thickness
    return {"sxx": rows[:, 1] / lz, "syy": rows[:, 2] / lz, "sxy": rows[:, 3] / lz,
            "z": rows[:, 4]}


def start_arrays(cohesive: Engine, rate: float) -> tuple:
    """The common start of the three runs: the Hooke-equivalent engine of ``cohesive`` sheared
    at ``rate`` [1/s] (:func:`micro.bench.hooke_equivalent`) and its state arrays, with the
    streaming velocity re-profiled to the new rate (v_x += (rate - rate_0) (y - y_mid), so the
    Lees-Edwards images move consistently) and no tangential springs (a LAMMPS data file
    carries no contact history, so LAMMPS starts without them)."""
    from micro.bench import hooke_equivalent
    start = hooke_equivalent(cohesive, rate)
    arrays = start.state.arrays()
    box = arrays["box"]
    arrays["velocity"][:, 0] += ((rate - cohesive.scene.lees_edwards.shear_rate)
                                 * (arrays["position"][:, 1] - box[1] - 0.5 * box[3]))
    arrays["spring"] = np.zeros_like(arrays["spring"])
    return start.scene, arrays


def fresh(scene, arrays) -> Engine:
    """An engine on ``arrays`` under ``scene`` with the forces of its law at this state
    (:meth:`Engine.setup_forces`, as LAMMPS' setup computes them)."""
    engine = Engine.from_arrays(scene, arrays)
    engine.setup_forces()
    return engine


def early_agreement(scene, arrays, steps: int) -> dict | None:
    """Step-by-step P and sigma_xy of the first ``steps`` steps of LAMMPS and of both engine
    runs from the common start: {run: {"max_first_10": (P, sigma_xy) largest |relative
    difference| to LAMMPS over steps 1-10, "at_end": (P, sigma_xy) at ``steps``}}. The same
    arithmetic gives round-off differences that chaos then amplifies; another convention
    differs from the first step. None without LAMMPS."""
    reference = lammps_series(fresh(scene, arrays), steps, 0, 1)
    if reference is None:
        return None
    runs = {"lammps_conventions": engine_series(with_lammps_conventions(fresh(scene, arrays)),
                                                steps, 0, 1),
            "toolkit_conventions": engine_series(fresh(scene, arrays), steps, 0, 1)}

    def relative(series):
        p = 0.5 * (np.asarray(series["sxx"]) + np.asarray(series["syy"]))
        p_ref = 0.5 * (reference["sxx"] + reference["syy"])
        return np.abs(p / p_ref - 1.0), np.abs(np.asarray(series["sxy"]) / reference["sxy"] - 1)

    out = {}
    for name, series in runs.items():
        dp, dxy = relative(series)
        out[name] = {"max_first_10": (float(dp[:10].max()), float(dxy[:10].max())),
                     "at_end": (float(dp[-1]), float(dxy[-1]))}
    return out


def one_packing(particles: int, seed: int, inertial_number: float, strain: float,
                discard: float, samples: int, early: int = 0) -> dict:
    """The three runs (module docstring) from the packing of ``seed``: {run: time means}
    (``lammps`` None without LAMMPS), the run parameters and, with ``early`` > 0, the
    step-by-step agreement of the first ``early`` steps (:func:`early_agreement`)."""
    from micro.bench import DEFAULT_WARMUP, STRESS, sheared_cohesive_engine
    from micro.contact.groups import shear_rate_for
    cohesive = sheared_cohesive_engine(particles, seed)
    cohesive.run(DEFAULT_WARMUP["sheared-cohesive"], sample_every=100)
    p = cohesive.scene.particles
    rate = shear_rate_for(inertial_number, p.mean_diameter, p.density, STRESS)
    scene, arrays = start_arrays(cohesive, rate)
    dt = scene.dt
    sample_every = max(1, int(round((strain - discard) / (rate * dt))) // samples)
    dropped = sample_every * int(round(discard / (rate * dt * sample_every)))
    steps = dropped + sample_every * samples
    series = {"lammps": lammps_series(fresh(scene, arrays), steps, dropped, sample_every),
              "lammps_conventions": engine_series(
                  with_lammps_conventions(fresh(scene, arrays)), steps, dropped, sample_every),
              "toolkit_conventions": engine_series(fresh(scene, arrays), steps, dropped,
                                                   sample_every)}
    return {"shear_rate": rate, "dt": dt, "steps": steps, "discarded_steps": dropped,
            "sample_every": sample_every,
            "early": early_agreement(scene, arrays, early) if early else None,
            "means": {name: None if x is None else time_means(x) for name, x in series.items()}}


def compare(particles: int, seeds: int, inertial_number: float, strain: float, discard: float,
            samples: int) -> dict:
    """One packing per seed 0 .. seeds-1; every run's quantities as a mean over the packings
    with a 95 % t interval, and the paired relative differences (this engine / LAMMPS - 1,
    per packing) with theirs. Against LAMMPS when it ran, else the toolkit's conventions
    against LAMMPS' in this engine."""
    packings = [one_packing(particles, seed, inertial_number, strain, discard, samples,
                            early=EARLY_STEPS if seed == 0 else 0) for seed in range(seeds)]
    reference = "lammps" if packings[0]["means"]["lammps"] is not None else "lammps_conventions"
    ran = [name for name in RUNS if packings[0]["means"][name] is not None]
    out = {"particles": particles, "seeds": seeds, "inertial_number": inertial_number,
           "strain": strain, "discard": discard, "samples": samples,
           "steps": packings[0]["steps"], "dt": packings[0]["dt"],
           "shear_rate": packings[0]["shear_rate"], "reference": reference,
           "per_packing": [p["means"] for p in packings],
           "early_agreement": packings[0]["early"],
           "runs": {name: {q: interval([p["means"][name][q] for p in packings])
                           for q in QUANTITIES} for name in ran},
           "relative_to_reference": {
               name: {q: interval([p["means"][name][q] / p["means"][reference][q] - 1.0
                                   for p in packings]) for q in QUANTITIES}
               for name in ran if name != reference}}
    return out


def main(argv=None):
    parser = CommandParser("python -m micro.peer_physics", __doc__)
    parser.add_argument("--particles", type=integer(16, 10**6), default=500,
                        help="discs in the periodic cell, >= 16")
    parser.add_argument("--seeds", type=integer(2, 1000), default=6,
                        help="independent packings (seeds 0 .. N-1), >= 2 for an interval")
    parser.add_argument("--inertial-number", type=real(0, 0.1, low_open=True), default=1e-2,
                        help="inertial number of the shear at 3 kPa, in (0, 0.1]")
    parser.add_argument("--strain", type=real(0, 100, low_open=True), default=1.0,
                        help="shear strain of each run, in (0, 100]")
    parser.add_argument("--discard", type=real(0), default=0.3,
                        help="strain dropped at the start of each run, >= 0 and < --strain")
    parser.add_argument("--samples", type=integer(10), default=100,
                        help="samples of the kept strain, >= 10")
    args = parser.parse_args(argv)
    if not args.discard < args.strain:
        parser.error(f"argument --discard: {args.discard:g} is not allowed: must be < --strain "
                     f"{args.strain:g}")
    result = compare(args.particles, args.seeds, args.inertial_number, args.strain,
                     args.discard, args.samples)
    print(f"{args.particles} discs x {args.seeds} packings, I = {args.inertial_number:g}: "
          f"strain {args.strain:g} in {result['steps']} steps, the last "
          f"{args.strain - args.discard:g} sampled {args.samples} times; mean over the "
          "packings +- 95 % t interval")
    print("| run | P [Pa] | mu_eff | Z |\n|---|---|---|---|")
    for name, stats in result["runs"].items():
        cells = " | ".join(f"{m:.5g} +- {h:.2g}" for m, h in (stats[q] for q in QUANTITIES))
        print(f"| {name} | {cells} |")
    early = result["early_agreement"]
    for name, stats in (early or {}).items():
        (p10, xy10), (p_end, xy_end) = stats["max_first_10"], stats["at_end"]
        print(f"{name} vs LAMMPS step by step (first packing): |dP/P| <= {p10:.1e}, "
              f"|d sigma_xy / sigma_xy| <= {xy10:.1e} over steps 1-10; {p_end:.1e}, "
              f"{xy_end:.1e} at step {EARLY_STEPS}")
    for name, rel in result["relative_to_reference"].items():
        print(f"{name} vs {result['reference']} (paired): " + ", ".join(
            f"{q} {100 * d:+.2f} +- {100 * h:.2f} %" for q, (d, h) in rel.items()))
    print(json.dumps(result))


if __name__ == "__main__":
    sys.exit(run(main, "python -m micro.peer_physics"))
