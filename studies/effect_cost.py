"""Study: what each DEM effect costs in the Jenike cell, and which effects matter (docs/results.md section 12).

``python -m studies.effect_cost [--quick] [--out DIR] [--particles N] [--steps S] [--repeat R]``
(options, ranges and exit statuses: ``--help`` and ``docs/cli.md``)

The default TiO2 scene: the 2D Jenike cell (:func:`micro.scenes.jenike.jenike_cell`; 1,000
discs, quick 200; d = 3 +- 0.5 um, rho = 4000 kg/m^3, Table 1 law kc = 8e8 N/m with f0 = 5 nN,
mu = 0.5, a rolling resistance mu_r = 0.1, k_r = k1 / 2 for the variant that switches it on;
kappa_s = 1e3, I = 1e-3, lid at 3 kPa, area fraction 0.82) is consolidated and sheared a little
with the default effects (``Effects()``: adhesion, plasticity, friction, rotation, damping on;
gravity and rolling off). From that state every variant is built as its own scene (same
positions, velocities, spins and walls; contact history starts afresh), one effect toggled
against the default, plus all on and all off. A switched-off effect with state (plasticity,
friction, rolling, rotation, gravity) is its own compiled kernel variant without that work;
adhesion and damping off are the same kernel with zero coefficients. Each variant is advanced
``--steps`` steps ``--repeat`` times, round robin in one process (so machine load drifts hit all
alike), and the best time per step is compared with the default's: wall and CPU time (of this
process) per step, and "CPU / strain", which also accounts for the variant's own dt (t_c over
its stiffest active branch: switching adhesion off removes the stiff kc = 8e8 N/m branch and
doubles dt). On a shared machine the CPU ratios are the steadier ones; the table states the
wall / CPU ratio of the timings.

The audit (:meth:`micro.dem.scene.Scene.audit`) of the default scene at sigma = 3 kPa and the
cell's shear rate (the audit's own estimate divides the wall speed by the box width, which for
this cell is not the shear zone) gives the dimensionless groups; the audit of each variant
gives its verdict on the toggled effect (e.g. "adhesion is off but |f_min| / (sigma d L_z) =
1.1 > 1e-2" says adhesion matters). Writes ``effect_cost.md`` and ``effect_cost.json``.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time

import numpy as np

from micro.cli import integer, run
from micro.contact import ContactModel, RollingParameters, table1_preset
from micro.dem.engine import Engine
from micro.dem.scene import Effects, Particles
from micro.scenes.jenike import jenike_cell, jenike_measurements
from studies.runner import headline, output_folder, parser, write_json

SIGMA = 3e3
DEFAULT = Effects()
FIELDS = [f.name for f in dataclasses.fields(Effects)]
#: effects whose switch removes state arrays (own kernel variant); the others zero coefficients
STATEFUL = {"gravity", "plasticity", "friction", "rolling", "rotation"}
#: the fewest discs :func:`micro.scenes.jenike.jenike_cell` accepts at area fraction 0.82 (each
#: ring at least 3 mean diameters high)
MIN_PARTICLES = 101


def model() -> ContactModel:
    """The Table 1 law kc = 8e8 N/m (f0 = 5 nN, mu = 0.5) with a rolling resistance."""
    base = table1_preset("cohesive_kc8e8")
    return ContactModel(base.normal, base.friction,
                        RollingParameters(mu_r=0.1, k_r=0.5 * base.normal.k1, restitution=0.5))


def variants() -> list[tuple[str, Effects]]:
    """(label, effects): the default, each effect toggled against it, all on, all off."""
    out = [("default", DEFAULT)]
    for name in FIELDS:
        on = not getattr(DEFAULT, name)
        changes = {name: on}
        if name == "rotation" and not on:
            changes["rolling"] = False
        if name == "rolling" and on:
            changes["rotation"] = True
        out.append((f"{name} {'on' if on else 'off'}", dataclasses.replace(DEFAULT, **changes)))
    out.append(("all on", Effects(**{name: True for name in FIELDS})))
    out.append(("all off", Effects.all_off()))
    return out


def continued_scene(scene, engine, effects: Effects):
    """A scene with ``effects`` that starts from ``engine``'s positions, velocities, spins and
    wall positions (walls keep their prescribed velocities and servos; history starts afresh)."""
    s = engine.state
    p = scene.particles
    spin = None if (s.omega is None or not effects.rotation) else s.omega[:, 0].copy()
    particles = Particles(s.position.copy(), p.radius, density=p.density, thickness=p.thickness,
                          velocity=s.velocity.copy(), angular_velocity=spin)
    walls = []
    for k, wall in enumerate(scene.walls):
        extent = None if wall.extent is None else tuple(float(e) for e in s.wall_ends[k])
        walls.append(dataclasses.replace(wall, offset=float(s.wall_offset[k]), extent=extent,
                                         length=wall.length))
    return scene.replace(particles=particles, walls=tuple(walls), effects=effects)


def audit_summary(scene, shear_rate) -> dict:
    audit = scene.audit(stress=SIGMA, shear_rate=shear_rate, warn=False)
    return {key: value for key, value in audit.items()}


def measure(engines: dict, steps: int, repeat: int) -> tuple[dict, dict]:
    """Wall and CPU (this process) times per step of every engine, timed round robin
    ``repeat`` times: ({label: [wall s/step]}, {label: [CPU s/step]})."""
    wall = {label: [] for label in engines}
    cpu = {label: [] for label in engines}
    for _ in range(repeat):
        for label, engine in engines.items():
            t0, c0 = time.perf_counter(), time.process_time()
            engine.advance(steps, observe=False)
            wall[label].append((time.perf_counter() - t0) / steps)
            cpu[label].append((time.process_time() - c0) / steps)
    return wall, cpu


def main(argv=None):
    arguments = parser("python -m studies.effect_cost", __doc__.splitlines()[0],
                       "results/effect_cost")
    arguments.add_argument("--particles", type=integer(MIN_PARTICLES, 20000), default=None,
                           help=f"discs in the Jenike cell, >= {MIN_PARTICLES} (rings at least "
                                "3 d high) (default: 1000; quick 200)")
    arguments.add_argument("--steps", type=integer(1), default=None,
                           help="steps per timing (default: 5000; quick 2000)")
    arguments.add_argument("--repeat", type=integer(1, 1000), default=None,
                           help="timings per variant, the best is reported (default: 5; "
                                "quick 3)")
    arguments.add_argument("--seed", type=integer(0), default=3,
                           help="packing seed")
    options = arguments.parse_args(argv)
    quick = options.quick
    particles = options.particles if options.particles is not None else (200 if quick else 1000)
    steps = options.steps if options.steps is not None else (2000 if quick else 5000)
    repeat = options.repeat if options.repeat is not None else (3 if quick else 5)
    start = time.perf_counter()
    cell = jenike_cell(particles, model=model(), sigma=SIGMA, area_fraction=0.82,
                       seed=options.seed, inertial=1e-3)
    scene, geometry = cell.scene, cell.geometry
    engine = cell.consolidate(cell.engine(), 10_000 if quick else 40_000)
    cell.travel(engine, (0.05 if quick else 0.2) * geometry.diameter)
    reading = jenike_measurements(engine, geometry)
    prepare_seconds = time.perf_counter() - start
    rate = geometry.scaling.shear_rate
    engines, scenes, compile_seconds = {}, {}, {}
    for label, effects in variants():
        variant = continued_scene(scene, engine, effects)
        scenes[label] = variant
        engines[label] = Engine(variant)
        t0 = time.perf_counter()
        engines[label].advance(200, observe=False)   # compile or load, and let contacts form
        compile_seconds[label] = time.perf_counter() - t0
    times, cpu_times = measure(engines, steps, repeat)
    default_best = min(times["default"])
    default_cpu = min(cpu_times["default"])
    rows = []
    for label, effects in variants():
        e = engines[label]
        e.advance(1, observe=True)
        best = min(times[label])
        audit = audit_summary(scenes[label], rate)
        toggled = label.split()[0] if label not in ("default", "all on", "all off") else None
        verdicts = [w for w in audit["warnings"] if toggled and toggled in w] if toggled \
            else audit["warnings"]
        rows.append({
            "variant": label, "effects": effects.key, "kernel_variant": (
                "own variant" if toggled in STATEFUL else
                "same kernel, zero coefficients" if toggled else "-"),
            "seconds_per_step": best, "median_seconds_per_step": float(np.median(times[label])),
            "ratio_per_step": best / default_best,
            "cpu_seconds_per_step": min(cpu_times[label]),
            "cpu_ratio_per_step": min(cpu_times[label]) / default_cpu,
            "wall_over_cpu": best / max(min(cpu_times[label]), 1e-300),
            "dt": scenes[label].dt,
            "ratio_per_strain": min(cpu_times[label]) / default_cpu * scenes["default"].dt
            / scenes[label].dt,
            "particle_steps_per_second": particles / best,
            "contacts_per_particle": e.coordination(), "first_call_seconds": compile_seconds[label],
            "audit_verdict": verdicts})
    audit = audit_summary(scenes["default"], rate)
    groups = {key: value for key, value in audit.items() if key != "warnings"}
    groups["kappa_s_physical"] = geometry.scaling.kappa_s_physical
    groups["stiffness_factor"] = geometry.scaling.stiffness_factor
    elapsed = time.perf_counter() - start
    table = markdown(rows, groups, audit["warnings"], particles, steps, repeat, reading)
    out = output_folder(options.out)   # only now: nothing is written if a run fails
    (out / "effect_cost.md").write_text(table + "\n")
    write_json(out / "effect_cost.json", {
        "rows": rows, "audit": groups, "audit_warnings": audit["warnings"],
        "particles": particles, "steps": steps, "repeat": repeat, "sigma": SIGMA,
        "prepare_seconds": prepare_seconds, "wall_seconds": elapsed,
        "lid_stress": reading.sigma_lid, "quick": quick, "markdown": table})
    print(table)
    print(f"wall time {elapsed:.1f} s; wrote {out}/effect_cost.md, .json")
    headline({"ratio_per_step": {r["variant"]: r["ratio_per_step"] for r in rows},
              "gravity_ratio": groups["gravity_ratio"], "bond_number": groups["bond_number"]})
    return {"rows": rows, "audit": groups, "warnings": audit["warnings"]}


def markdown(rows, groups, warnings, particles, steps, repeat, reading) -> str:
    lines = [f"Jenike cell, {particles} discs, best of {repeat} x {steps} steps per variant "
             f"(round robin, one process, one thread); lid stress at the start "
             f"{reading.sigma_lid:.0f} Pa.", "",
             "| effects | kernel | wall / step vs default | CPU / step vs default | "
             "CPU / strain vs default | M particle-steps/s | contacts/particle | "
             "audit on the toggled effect |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        verdict = "; ".join(r["audit_verdict"]).replace("|", "\\|") or "-"
        lines.append(f"| {r['variant']} | {r['kernel_variant']} | {r['ratio_per_step']:.2f} | "
                     f"{r['cpu_ratio_per_step']:.2f} | {r['ratio_per_strain']:.2f} | "
                     f"{r['particle_steps_per_second'] / 1e6:.2f} | "
                     f"{r['contacts_per_particle']:.2f} | {verdict} |")
    load = float(np.median([r["wall_over_cpu"] for r in rows]))
    lines.append("")
    lines.append(f"Wall / CPU time of the timings: {load:.2f} (1 on an idle core; above it the "
                 "machine was shared and the CPU ratios are the steadier ones).")
    g = groups
    lines += ["", "Audit of the default TiO2 scene (d = 3 um, rho = 4000 kg/m^3, sigma = 3 kPa, "
              "L_z = d):", "",
              "| group | value |", "|---|---|",
              f"| typical contact force sigma d L_z | {g['typical_contact_force'] * 1e9:.1f} nN |",
              f"| gravity ratio m g / (sigma d L_z) | {g['gravity_ratio']:.2e} |",
              f"| granular Bond number Bo = abs(f_pull) / (sigma d L_z) | {g['bond_number']:.2f} |",
              f"| gravity Bond number abs(f_pull) / (m g) | {g['gravity_bond_number']:.2e} |",
              f"| stiffness number kappa_s (scaled / physical) | {g['stiffness_number']:.3g} / "
              f"{g['kappa_s_physical']:.3g} |",
              f"| inertial number I | {g['inertial_number']:.2e} |",
              f"| dt / t_c-limit | {g['dt']:.3g} s / {g['critical_time_step']:.3g} s |",
              "", "Audit warnings of the default scene: "
              + ("; ".join(warnings).replace("|", "\\|") if warnings else "none") + "."]
    if not math.isfinite(g["gravity_ratio"]):
        lines.append("(no confining stress known)")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.effect_cost"))
