"""DEM throughput benchmark: a dense polydisperse packing under slow Lees-Edwards shear.

    python -m micro.bench --particles 2000 --steps 2000 [--threads T] [--effects full]
                          [--lammps] [--effect-table]
    python -m micro.bench --workload sheared-cohesive --particles 2000 [--replicas R]
                          [--threads T] [--lammps]

Packing: area fraction 0.84 (``--phi``), diameters 3 +- 0.5 um uniform, TiO2 density, L_z = d;
Table 1 cohesive model (k1 = 1e8, k2 = 2e8, kc = 2e8 N/m, f0 = 5 nN, mu = 0.5, k_t = 2/7 k1,
e = 0.5) scaled by 1e-6 (kappa_s ~ 1e4 at 3 kPa); shear rate from I = 1e-3 at 3 kPa.
``--effects``: ``full`` (Luding + adhesion + plasticity + friction + rotation + damping),
``lammps`` (linear spring-dashpot + Coulomb friction + rotation: LAMMPS gran/hooke/history
physics), ``all`` (full + rolling + gravity) or a comma list of effect names switched on.
Prints particle-steps per second, contacts per particle, first-call (compile or cache load)
time, and as the last line a JSON object. Options are checked before any work (``--help``;
exit statuses in ``docs/cli.md``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

import numba
import numpy as np

from micro.cli import CommandParser, integer, real, run
from micro.contact import ContactModel, RollingParameters, table1_preset
from micro.contact.groups import shear_rate_for
from micro.dem.engine import Engine
from micro.dem.lammps import write_lammps_data
from micro.dem.packing import random_packing
from micro.dem.scene import Effects, LeesEdwards, Scene

PRESETS = {
    "full": Effects(gravity=False, adhesion=True, plasticity=True, friction=True, rolling=False,
                    rotation=True, damping=True),
    "lammps": Effects(gravity=False, adhesion=False, plasticity=False, friction=True,
                      rolling=False, rotation=True, damping=True),
    "all": Effects(gravity=True, adhesion=True, plasticity=True, friction=True, rolling=True,
                   rotation=True, damping=True),
}
SCALE = 1e-6
STRESS = 3e3  # Pa


def parse_effects(text: str) -> Effects:
    """An argparse ``type`` for ``--effects``: a preset name or a comma list of effect names."""
    if text in PRESETS:
        return PRESETS[text]
    names = {n.strip() for n in text.split(",") if n.strip()}
    fields = {f.name for f in dataclasses.fields(Effects)}
    unknown = names - fields
    if unknown or not names:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be a preset of {', '.join(sorted(PRESETS))} or a "
            f"comma list of effects of {','.join(sorted(fields))}"
            + (f" (unknown: {', '.join(sorted(unknown))})" if unknown else ""))
    return Effects(**{f: f in names for f in fields})


def bench_model() -> ContactModel:
    base = table1_preset("cohesive_kc2e8").scaled(SCALE)
    return ContactModel(base.normal, base.friction,
                        RollingParameters(mu_r=0.1, k_r=0.5 * base.normal.k1, restitution=0.5))


def make_scene(particles, box, effects: Effects) -> Scene:
    d = particles.mean_diameter
    rate = shear_rate_for(1e-3, d, particles.density, STRESS)   # I = 1e-3
    return Scene(particles, bench_model(), box, effects=effects,
                 lees_edwards=LeesEdwards(rate))


def measure(scene: Scene, steps: int, threads: int, warmup: int, repeat: int = 1) -> dict:
    """Time ``steps`` steps ``repeat`` times after a warm-up; report the best and the median
    (on a shared machine the best run is the least disturbed one)."""
    t0 = time.perf_counter()
    engine = Engine(scene, threads=threads)
    setup = time.perf_counter() - t0
    engine.advance(1, observe=False)
    first = engine.first_call_seconds
    engine.advance(warmup, observe=False)
    rebuilds = engine.state.rebuilds
    times = []
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        engine.advance(steps - 1, observe=False)
        engine.advance(1, observe=True)
        times.append(time.perf_counter() - t0)
    n = scene.particles.count
    best = min(times)
    return {"particle_steps_per_s": n * steps / best,
            "median_particle_steps_per_s": n * steps / float(np.median(times)),
            "contacts_per_particle": engine.coordination(), "particles": n, "steps": steps,
            "threads": threads, "seconds": best, "repeat": len(times), "first_call_s": first,
            "setup_s": setup, "rebuilds": (engine.state.rebuilds - rebuilds) / len(times),
            "effects": scene.effects.key, "dt": scene.dt, "engine": engine}


def lammps_dashpots(scene: Scene) -> tuple[float, float]:
    """(gamma_n, gamma_t) [1/s] of LAMMPS ``gran/hooke/history`` (F = -gamma m_eff v) that
    give the restitutions of the scene's normal law and friction at the median pair mass
    m = median(m_i) / 2: gamma = 2 zeta sqrt(k / m) with k = k1 and k_t."""
    model = scene.kernel_contact
    m_typ = float(np.median(scene.particles.mass)) / 2.0
    return (2 * model.normal.damping_ratio * math.sqrt(model.normal.k1 / m_typ),
            2 * model.friction.damping_ratio * math.sqrt(model.friction.k_t / m_typ))


def lammps_executable() -> str | None:
    """The LAMMPS binary on the PATH (``lmp`` or ``lmp_serial``); None, with a note on stderr,
    without one."""
    exe = shutil.which("lmp") or shutil.which("lmp_serial")
    if exe is None:
        print("LAMMPS not found (apt-get install lammps): its runs are skipped", file=sys.stderr)
    return exe


def run_lammps(scene: Scene, steps: int, warmup: int, state=None) -> dict | None:
    """Time LAMMPS ``gran/hooke/history`` (one core, ``bench_lammps.in``) on the packing of
    ``scene`` or, with ``state`` (a :class:`~micro.dem.state.State` of a Lees-Edwards scene), on
    that state: its positions, velocities and spins, its box, and its Lees-Edwards offset as the
    tilt xy of LAMMPS' triclinic box (:func:`micro.dem.lammps.write_lammps_data`). None without
    LAMMPS."""
    exe = lammps_executable()
    if exe is None:
        return None
    p = scene.particles
    model = scene.kernel_contact
    n = p.count
    template = open(os.path.join(os.path.dirname(__file__), "dem", "bench_lammps.in")).read()
    with tempfile.TemporaryDirectory() as tmp:
        data = os.path.join(tmp, "packing.data")
        write_lammps_data(data, scene, state, title="micro.bench packing")
        gamman, gammat = lammps_dashpots(scene)
        text = template.format(data=data, kn=model.normal.k1, kt=model.friction.k_t,
                               gamman=gamman, gammat=gammat, mu=model.friction.mu_s,
                               skin=scene.skin, rate=scene.lees_edwards.shear_rate,
                               dt=scene.dt, thermo=steps, warmup=warmup, steps=steps,
                               area_density=p.density * p.thickness)
        inp = os.path.join(tmp, "in.bench")
        with open(inp, "w") as f:
            f.write(text)
        env = dict(os.environ, OMP_NUM_THREADS="1")
        out = subprocess.run([exe, "-in", inp, "-log", os.path.join(tmp, "log")],
                             capture_output=True, text=True, env=env, cwd=tmp)
        log = out.stdout
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps", log)
    if out.returncode != 0 or len(loops) < 2:
        print("LAMMPS failed:\n" + log[-3000:] + out.stderr[-2000:], file=sys.stderr)
        return None
    seconds = float(loops[-1][0])
    neigh = re.findall(r"Ave neighs/atom = ([0-9.eE+-]+)", log)
    return {"particle_steps_per_s": n * steps / seconds, "seconds": seconds,
            "ave_neighs_per_atom": float(neigh[-1]) if neigh else None}


def effect_table(particles, box, steps, threads, warmup, repeat) -> str:
    rows = []
    base = PRESETS["all"]
    cases = [("all on", base)] + [
        (f"{name} off", dataclasses.replace(base, **{name: False},
                                             **({"rolling": False} if name == "rotation"
                                                else {})))
        for name in ("gravity", "adhesion", "plasticity", "friction", "rolling", "rotation",
                     "damping")]
    ref = None
    for label, eff in cases:
        r = measure(make_scene(particles, box, eff), steps, threads, warmup, repeat)
        ref = ref or r["particle_steps_per_s"]
        rows.append(f"| {label} | {r['particle_steps_per_s'] / 1e6:.2f} | "
                    f"{r['particle_steps_per_s'] / ref:.2f} | {r['contacts_per_particle']:.2f} |")
    head = ("| effects | M particle-steps/s | vs all on | contacts/particle |\n"
            "|---|---|---|---|")
    return head + "\n" + "\n".join(rows)


WORKLOADS = ("free-shear", "sheared-cohesive")
#: warm-up steps of each workload when ``--warmup`` is not given (the sheared-cohesive cell
#: needs about 1,000 steps for its height servo to bring sigma_yy to 3 kPa from the packing)
DEFAULT_WARMUP = {"free-shear": 200, "sheared-cohesive": 2000}


def sheared_cohesive_engine(particles: int, seed: int, threads: int = 1) -> Engine:
    """The real workload of the shear tests: a stress-controlled periodic cell of the kc = 8e8
    law at 3 kPa (``micro.scenes.periodic_shear.periodic_shear_cell``: scaled to kappa_s = 1e3,
    sheared at I = 1e-3, the in-kernel height servo on)."""
    from micro.scenes.periodic_shear import periodic_shear_cell
    cell = periodic_shear_cell(table1_preset("cohesive_kc8e8"), sigma=STRESS,
                               particles=particles, seed=seed)
    return cell.engine(threads=threads)


def hooke_equivalent(engine: Engine, shear_rate: float | None = None) -> Engine:
    """An engine on the current state of ``engine`` (positions, velocities, spins, box height,
    Lees-Edwards offset, tangential springs) with the physics LAMMPS ``gran/hooke/history``
    has: the linear spring k1 (no plasticity, no adhesion), Coulomb friction with tangential
    history, rotation, damping; Lees-Edwards shear at the same rate (or ``shear_rate`` [1/s])
    and fixed volume (no height servo), same time step."""
    from micro.dem.scene import Box, Particles
    s = engine.state
    scene = engine.scene
    lo_x, lo_y, l_x, l_y = (float(v) for v in s.box[:4])
    particles = Particles(s.position.copy(), s.radius.copy(), scene.particles.density,
                          scene.particles.thickness, velocity=s.velocity.copy(),
                          angular_velocity=None if s.omega is None else s.omega.copy())
    equivalent = Scene(particles, scene.contact, Box((lo_x, lo_y), (lo_x + l_x, lo_y + l_y),
                                                      (True, True)),
                       effects=PRESETS["lammps"], dt=scene.dt,
                       lees_edwards=LeesEdwards(scene.lees_edwards.shear_rate
                                                if shear_rate is None else shear_rate),
                       name="hooke-equivalent")
    return Engine.from_arrays(equivalent, s.arrays())


def _ensemble_pass(engines, threads, steps, sample_every):
    """One timed pass: every engine runs ``steps`` steps (sampling on) on ``threads`` worker
    threads; returns (wall seconds, python_fraction)."""
    from micro.dem.ensemble import Ensemble
    ensemble = Ensemble(engines, threads=threads)
    outcome = ensemble.run(steps, sample_every=sample_every)
    if outcome.diverged:
        raise RuntimeError(f"benchmark replicas diverged: {sorted(outcome.diverged)}")
    return ensemble.wall_seconds, ensemble.python_fraction


def _engine_pass(engine, steps, sample_every):
    k0 = engine.kernel_seconds
    t0 = time.perf_counter()
    engine.run(steps, sample_every=sample_every)
    seconds = time.perf_counter() - t0
    return seconds, 1.0 - (engine.kernel_seconds - k0) / seconds


def measure_workload(particles: int, seed: int, replicas: int, threads: int, steps: int,
                     warmup: int, repeat: int, sample_every: int) -> dict:
    """Time the sheared-cohesive workload: ``replicas`` cells (seeds seed, seed + 1, ...) each
    ``warmup`` untimed steps, then ``repeat`` timed passes of ``steps`` steps (servo and
    sampling on, ``engine.run(steps, sample_every=...)``).

    ``threads`` > 1 with ``replicas`` > 1: the replicas run as an ensemble on ``threads`` worker
    threads (:mod:`micro.dem.ensemble`); with one replica: the parallel kernel on the one cell
    (a copy of its state). Every pass with more than one thread alternates with a one-thread
    pass of the same replicas (one after another), so ``speedup_vs_one_thread`` compares runs of
    the same command. ``python_fraction``: the share of the worker threads' wall time spent
    outside the compiled kernel (sampling, neighbour rebuilds, Python glue)."""
    engines = [sheared_cohesive_engine(particles, seed + k) for k in range(replicas)]
    first = []
    for engine in engines:
        engine.advance(1, observe=False)
        first.append(engine.first_call_seconds)
        engine.run(warmup, sample_every=sample_every)
    parallel = None
    if threads > 1 and replicas == 1:
        parallel = Engine.from_arrays(engines[0].scene, engines[0].state.arrays(),
                                      threads=threads)
        parallel.run(max(warmup // 10, 1), sample_every=sample_every)   # compile / load
    one, many = [], []
    for _ in range(max(1, repeat)):
        one.append(_ensemble_pass(engines, 1, steps, sample_every))
        if threads > 1:
            many.append(_engine_pass(parallel, steps, sample_every) if parallel is not None
                        else _ensemble_pass(engines, threads, steps, sample_every))
    timed = many or one
    best = min(range(len(timed)), key=lambda k: timed[k][0])
    seconds, fraction = timed[best]
    work = particles * replicas * steps
    result = {"particle_steps_per_s": work / seconds,
              "median_particle_steps_per_s": work / float(np.median([t for t, _ in timed])),
              "python_fraction": fraction,
              "contacts_per_particle": float(np.mean([e.coordination() for e in engines])),
              "particles": particles, "replicas": replicas, "threads": threads,
              "steps": steps, "sample_every": sample_every, "seconds": seconds,
              "repeat": len(timed), "first_call_s": max(first),
              "effects": engines[0].scene.effects.key, "slots": engines[0].scene.slots.key,
              "dt": engines[0].scene.dt}
    one_best = min(t for t, _ in one)
    result["one_thread_particle_steps_per_s"] = work / one_best
    result["speedup_vs_one_thread"] = one_best / seconds
    result["engine"] = engines[0]
    return result


def compare_with_lammps(engine: Engine, steps: int, warmup: int, repeat: int) -> dict | None:
    """LAMMPS ``gran/hooke/history`` (one core) and this engine on the Hooke-equivalent state of
    ``engine`` (:func:`hooke_equivalent`), best of ``repeat`` each, alternated; None without
    LAMMPS."""
    equivalent = hooke_equivalent(engine)
    ours, theirs = [], []
    for _ in range(max(1, repeat)):
        ours.append(measure_engine(equivalent, steps))
        run = run_lammps(equivalent.scene, steps, warmup, state=equivalent.state)
        if run is not None:
            theirs.append(run["particle_steps_per_s"])
    if not theirs:
        return None
    return {"lammps_particle_steps_per_s": max(theirs),
            "equivalent_particle_steps_per_s": max(ours),
            "equivalent_contacts_per_particle": equivalent.coordination()}


def measure_engine(engine: Engine, steps: int) -> float:
    """Particle-steps per second of ``steps`` unobserved steps (one observed last) of
    ``engine``."""
    t0 = time.perf_counter()
    engine.advance(steps - 1, observe=False)
    engine.advance(1, observe=True)
    return engine.state.count * steps / (time.perf_counter() - t0)


def main(argv=None):
    parser = CommandParser("python -m micro.bench", __doc__)
    parser.add_argument("--particles", type=integer(16, 10**6), default=2000,
                        help="discs in the periodic cell, >= 16 (4 x 4)")
    parser.add_argument("--steps", type=integer(1), default=2000,
                        help="time steps per timed repetition")
    parser.add_argument("--threads", type=integer(1, numba.config.NUMBA_NUM_THREADS), default=1,
                        help="kernel threads, at most numba's thread count "
                             f"({numba.config.NUMBA_NUM_THREADS} here)")
    parser.add_argument("--effects", type=parse_effects, default="full",
                        help=f"effects switched on: a preset of {', '.join(PRESETS)} or a comma "
                             "list of effect names (default: full)")
    parser.add_argument("--phi", type=real(0, 0.95, low_open=True), default=0.84,
                        help="area fraction of the packing [-]")
    parser.add_argument("--seed", type=integer(0), default=0,
                        help="packing seed (default: 0)")
    parser.add_argument("--warmup", type=integer(0), default=None,
                        help="untimed steps before the timing (default: "
                             + ", ".join(f"{k} {v}" for k, v in DEFAULT_WARMUP.items()) + ")")
    parser.add_argument("--repeat", type=integer(1, 1000), default=3,
                        help="timed repetitions (best reported, median too)")
    parser.add_argument("--lammps", action="store_true", help="also time LAMMPS, same packing")
    parser.add_argument("--workload", choices=WORKLOADS, default="free-shear",
                        help="free-shear: the packing below under Lees-Edwards shear at fixed "
                             "volume; sheared-cohesive: the shear tests' stress-controlled "
                             "periodic cell of the kc = 8e8 law, servo and sampling on")
    parser.add_argument("--sample-every", type=integer(1), default=100,
                        help="sheared-cohesive: steps between samples")
    parser.add_argument("--replicas", type=integer(1, 1024), default=1,
                        help="sheared-cohesive: independent cells (seeds seed, seed + 1, ...) "
                             "run as an ensemble on --threads worker threads")
    parser.add_argument("--effect-table", action="store_true",
                        help="also time every effect switched off in turn (a Markdown table)")
    args = parser.parse_args(argv)
    warmup = DEFAULT_WARMUP[args.workload] if args.warmup is None else args.warmup
    if args.workload == "sheared-cohesive":
        if args.effect_table:
            parser.error("--effect-table is for --workload free-shear")
        r = measure_workload(args.particles, args.seed, args.replicas, args.threads,
                             args.steps, warmup, args.repeat, args.sample_every)
        engine = r.pop("engine")
        print(f"sheared-cohesive: {r['particles']} discs x {r['replicas']} replicas, slots "
              f"{r['slots']}, threads = {r['threads']}, dt = {r['dt']:.3e} s")
        print(f"{r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s (best of "
              f"{r['repeat']}: {r['steps']} steps in {r['seconds']:.3f} s), python_fraction "
              f"{r['python_fraction']:.3f}, {r['contacts_per_particle']:.2f} contacts/particle")
        if args.threads > 1:
            print(f"one thread, same replicas, same command: "
                  f"{r['one_thread_particle_steps_per_s'] / 1e6:.3f} M particle-steps/s; "
                  f"speedup {r['speedup_vs_one_thread']:.2f}")
        if args.lammps:
            lmp = compare_with_lammps(engine, args.steps, 200, args.repeat)
            if lmp is not None:
                r.update(lmp)
                r["ratio"] = r["one_thread_particle_steps_per_s"] / \
                    lmp["lammps_particle_steps_per_s"]
                r["equivalent_ratio"] = lmp["equivalent_particle_steps_per_s"] / \
                    lmp["lammps_particle_steps_per_s"]
                print(f"LAMMPS gran/hooke/history on the Hooke-equivalent state (1 core): "
                      f"{lmp['lammps_particle_steps_per_s'] / 1e6:.3f} M particle-steps/s; "
                      f"ratio (this workload, one thread) {r['ratio']:.2f}; same physics "
                      f"{lmp['equivalent_particle_steps_per_s'] / 1e6:.3f} M, ratio "
                      f"{r['equivalent_ratio']:.2f}")
        print(json.dumps(r))
        return
    if args.replicas != 1:
        parser.error("--replicas is for --workload sheared-cohesive")
    t0 = time.perf_counter()
    particles, box = random_packing(args.particles, args.phi, seed=args.seed)
    print(f"packing: {args.particles} discs, phi = {args.phi}, box {box.length[0]:.3e} x "
          f"{box.length[1]:.3e} m ({time.perf_counter() - t0:.1f} s)")
    if args.effect_table:
        print(effect_table(particles, box, args.steps, args.threads, warmup, args.repeat))
    scene = make_scene(particles, box, args.effects)
    r = measure(scene, args.steps, args.threads, warmup, args.repeat)
    r.pop("engine")
    print(f"effects: {r['effects']}  dt = {r['dt']:.3e} s  threads = {r['threads']}")
    print(f"first call (compile or cache load + 1 step): {r['first_call_s']:.2f} s")
    print(f"{r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s "
          f"(best of {r['repeat']}: {r['steps']} steps in {r['seconds']:.3f} s; median "
          f"{r['median_particle_steps_per_s'] / 1e6:.3f} M), "
          f"{r['contacts_per_particle']:.2f} contacts/particle")
    if args.lammps:
        runs = [run_lammps(scene, args.steps, warmup) for _ in range(max(1, args.repeat))]
        runs = [x for x in runs if x is not None]
        lmp = max(runs, key=lambda x: x["particle_steps_per_s"]) if runs else None
        if lmp is not None:
            r["lammps_particle_steps_per_s"] = lmp["particle_steps_per_s"]
            r["ratio_vs_lammps"] = r["particle_steps_per_s"] / lmp["particle_steps_per_s"]
            print(f"LAMMPS gran/hooke/history (1 core, best of {len(runs)}): "
                  f"{lmp['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s; ratio "
                  f"{r['ratio_vs_lammps']:.2f}")
    print(json.dumps(r))


if __name__ == "__main__":
    sys.exit(run(main, "python -m micro.bench"))
