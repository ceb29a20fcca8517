"""The runs of :mod:`studies.accuracy_cost`: one periodic shear run (:func:`dem_task`, with the
optional steady-state cohesion leg and contact snapshots) and one FEM split-box run
(:func:`fem_task`), module-level functions of plain data in and out, so they pickle to any
executor (a process pool, a dask.distributed cluster); :func:`estimated_cost` sizes and orders
the DEM runs. What they measure and how is the study's docstring
(:mod:`studies.accuracy_cost.cli`).
"""

from __future__ import annotations

import math
import time

import numpy as np

MODEL = "cohesive_kc8e8"
SIGMA = 3e3                     # Pa
COHESION_FRACTION = 0.3         # second normal stress of the steady-state locus, x sigma
DEFAULT_CONTROL_INTERVAL = 5    # LeesEdwards default at N_c = 50
STEPS_PER_STRAIN_1E3 = 2.73e5   # measured 1 / (gamma_dot dt) at kappa_s = 1e3, I = 1e-2, N_c = 50
FEM = dict(c=1000.0, phi=30.0, psi=30.0, sigma=SIGMA, nu=0.3, length=3.0, height=1.0,
           n_steps=30)


# ----------------------------------------------------------------------------- DEM task
def _block_stats(tau_blocks, sigma_blocks):
    tau = np.concatenate(tau_blocks)
    sigma = np.concatenate(sigma_blocks)
    ratios = np.array([t.mean() / s.mean() for t, s in zip(tau_blocks, sigma_blocks)])
    # blocks of twice the length: neighbouring blocks are correlated when the stress wanders
    # over strains longer than a block; the larger of the two estimates is reported
    pairs = [(np.concatenate(tau_blocks[k:k + 2]), np.concatenate(sigma_blocks[k:k + 2]))
             for k in range(0, len(tau_blocks) - 1, 2)]
    doubled = np.array([t.mean() / s.mean() for t, s in pairs])
    se = ratios.std(ddof=1) / math.sqrt(ratios.size)
    se_doubled = doubled.std(ddof=1) / math.sqrt(doubled.size) if doubled.size > 1 else se
    return {"tau_over_sigma": float(tau.mean() / sigma.mean()),
            "tau_over_sigma_se": float(max(se, se_doubled)),
            "tau_over_sigma_se_blocks": [float(se), float(se_doubled)],
            "block_values": ratios.tolist(), "tau": float(tau.mean()),
            # second half of the window against the first: a trend left by the transient
            "drift": float((ratios[ratios.size // 2:].mean() - ratios[:ratios.size // 2].mean())
                           / ratios.mean()),
            "sigma": float(sigma.mean()),
            "tau_blocks": [float(t.mean()) for t in tau_blocks],
            "sigma_blocks": [float(s.mean()) for s in sigma_blocks]}


def _shear_leg(engine, transient, window, blocks, samples_per_block, snapshots=0):
    """Shear ``transient`` (discarded) then ``window`` in ``blocks`` blocks at the engine's
    servo stress; snapshots of the contacts at the end of the last ``snapshots`` blocks.
    Returns (statistics, snapshots, seconds spent on snapshots)."""
    from micro.dem.arrays import contact_arrays
    from micro.scenes.periodic_shear import shear_record
    scene = engine.scene
    rate = scene.lees_edwards.shear_rate
    per_strain = 1.0 / (rate * scene.dt)
    steps = max(int(round(transient * per_strain)), 1)
    engine.run(steps, sample_every=max(steps // 20, 1))
    block_steps = max(int(round(window / blocks * per_strain)), samples_per_block)
    every = max(block_steps // samples_per_block, 1)
    tau_blocks, sigma_blocks, frames, snap_seconds = [], [], [], 0.0
    for block in range(blocks):
        record = shear_record(engine.run(block_steps, sample_every=every), rate)
        tau_blocks.append(record["tau"])
        sigma_blocks.append(record["sigma"])
        if block >= blocks - snapshots:
            t0 = time.perf_counter()
            state = engine.state
            frames.append({"arrays": contact_arrays(engine), "origin": state.box_origin.copy(),
                           "length": state.box_length.copy(),
                           "le_offset": state.lees_edwards_offset,
                           "le_velocity": state.lees_edwards_velocity})
            snap_seconds += time.perf_counter() - t0
    stats = _block_stats(tau_blocks, sigma_blocks)
    stats["coordination"] = float(engine.coordination())
    stats["steps"] = steps + blocks * block_steps
    return stats, frames, snap_seconds


def dem_task(params: dict) -> dict:
    """One periodic shear run (the study's docstring) from plain data; picklable, for any
    executor.

    ``params``: particles, kappa_s, inertial, steps_per_contact, seed, transient, window,
    blocks, samples_per_block; optional cohesion (bool), snapshots (int), model, sigma.
    Returns plain data: the statistics, the cohesion leg, the run record and the timings."""
    from micro.contact import table1_preset
    from micro.dem.engine import Engine
    from micro.dem.scene import LeesEdwards
    from micro.scenes.periodic_shear import periodic_shear_cell, with_normal_stress

    start, cpu_start = time.perf_counter(), time.process_time()
    p = dict(params)
    sigma = float(p.get("sigma", SIGMA))
    cell = periodic_shear_cell(table1_preset(p.get("model", MODEL)), sigma=sigma,
                               particles=int(p["particles"]), seed=int(p["seed"]),
                               kappa_s=float(p["kappa_s"]), inertial=float(p["inertial"]))
    n_c = float(p["steps_per_contact"])
    le = cell.scene.lees_edwards
    interval = max(1, int(round(DEFAULT_CONTROL_INTERVAL * n_c / 50.0)))
    scene = cell.scene.replace(
        steps_per_contact=n_c,
        lees_edwards=LeesEdwards(le.shear_rate, normal_stress=sigma,
                                 relaxation_contacts=le.relaxation_contacts,
                                 control_interval=interval))
    engine = Engine(scene)
    stats, frames, snap_seconds = _shear_leg(engine, p["transient"], p["window"], p["blocks"],
                                            p["samples_per_block"], int(p.get("snapshots", 0)))
    groups = engine.dimensionless_groups(stress=sigma)
    first = engine.first_call_seconds or 0.0
    leg_seconds = time.perf_counter() - start - first - snap_seconds
    leg_cpu = time.process_time() - cpu_start - first - snap_seconds
    result = {"params": p, **stats, "dt": scene.dt, "steps_per_unit_strain":
              1.0 / (le.shear_rate * scene.dt), "control_interval": interval,
              "particle_steps": stats["steps"] * int(p["particles"]),
              "max_overlap_over_diameter": groups.get("max_overlap_over_diameter"),
              "scaling": cell.scaling.to_dict(), "first_call_seconds": first,
              "wall_seconds": leg_seconds, "cpu_seconds": leg_cpu, "snapshots": frames}
    if p.get("cohesion"):
        low = COHESION_FRACTION * sigma
        engine = with_normal_stress(engine, low, shear_rate=le.shear_rate
                                    * math.sqrt(COHESION_FRACTION))
        t0, c0 = time.perf_counter(), time.process_time()
        low_stats, _, _ = _shear_leg(engine, p["transient"], p["window"], p["blocks"],
                                     p["samples_per_block"])
        s1, t1 = np.array(stats["sigma_blocks"]), np.array(stats["tau_blocks"])
        s2, t2 = np.array(low_stats["sigma_blocks"]), np.array(low_stats["tau_blocks"])
        intercept = lambda sa, ta, sb, tb: ta - sa * (ta - tb) / (sa - sb)  # noqa: E731
        blocks = intercept(s1, t1, s2, t2)
        m = 2 * (blocks.size // 2)
        pair = lambda x: 0.5 * (x[0:m:2] + x[1:m:2])  # noqa: E731 (blocks twice as long)
        doubled = intercept(pair(s1), pair(t1), pair(s2), pair(t2))
        se = max(blocks.std(ddof=1) / math.sqrt(blocks.size),
                 doubled.std(ddof=1) / math.sqrt(doubled.size) if doubled.size > 1 else 0.0)
        result["cohesion"] = {
            "c_ss": float(intercept(stats["sigma"], stats["tau"], low_stats["sigma"],
                                    low_stats["tau"])),
            "c_ss_se": float(se),
            "tan_phi_ss": float((stats["tau"] - low_stats["tau"])
                                / (stats["sigma"] - low_stats["sigma"])),
            "low": low_stats, "sigma_low_target": low,
            "wall_seconds": leg_seconds + time.perf_counter() - t0,
            "cpu_seconds": leg_cpu + time.process_time() - c0}
    return result


def estimated_cost(params: dict) -> float:
    """Particle-steps of a DEM task (the estimate used to order and size the runs)."""
    per_strain = (STEPS_PER_STRAIN_1E3 * params["steps_per_contact"] / 50.0
                  * math.sqrt(params["kappa_s"] / 1e3) * 1e-2 / params["inertial"])
    legs = 2 if params.get("cohesion") else 1
    return legs * params["particles"] * per_strain * (params["transient"] + params["window"])


# ----------------------------------------------------------------------------- FEM task
def fem_task(params: dict) -> dict:
    """One FEM split-box run at ``params["ny"]`` (plain data in and out, picklable)."""
    from macro.materials import MohrCoulomb
    from macro.shear_cell import SplitBox, run_shear_cell
    p = {**FEM, **params}
    start, cpu_start = time.perf_counter(), time.process_time()
    material = MohrCoulomb(p["c"], p["phi"], p["psi"], 1000.0 * (p["sigma"] + p["c"]), p["nu"])
    run = run_shear_cell(material, p["sigma"], SplitBox(p["length"], p["height"], int(p["ny"])),
                         n_steps=int(p["n_steps"]))
    return {"params": p, **run.summary(), "wall_seconds": time.perf_counter() - start,
            "cpu_seconds": time.process_time() - cpu_start}
