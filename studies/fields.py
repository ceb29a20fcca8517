"""Study: coarse-grained fields of a sheared Jenike cell, and what the width costs.

``python -m studies.fields [--quick] [--out DIR] [--seed S]`` (exit statuses: ``docs/cli.md``)

A 2D Jenike cell (:mod:`micro.scenes.jenike`; Table 1 law kc = 8e8 N/m with f0 = 5 nN, scaled
to kappa_s = 1e3, I = 1e-3 over a 10 d shear zone; ``--quick`` I = 1e-2) is filled below
jamming and consolidated at 3 kPa as :mod:`studies.shear_band` does
(:mod:`micro.scenes.jenike_preparation`: temporary law with mu_prep = MU_PREP, then the real
law with a fresh contact history, so the fill stores no plastic preload), and sheared; over
the last part of the shear snapshots of the contacts are taken (``micro.dem.arrays``) and
coarse-grained (:func:`homogenize.coarse_grain.coarse_grain`, Gaussian kernel cut at 5 w,
time-averaged over the snapshots) on a grid of spacing d/4: solid fraction, stress (contact +
kinetic, compression positive), fabric anisotropy, spin and the excess rotation
spin - vorticity/2 (rotations are active in the shear band). Written as VTK image data
(``fields.vti``), HDF5 (``fields.h5``) and PNG maps (``fields.png``). The plateau: the mean
shear stress sigma_xy of the cell interior against the width w = 0.25 d ... 2 d, with the wall
time of each coarse-graining (``fields_width.png``, ``fields.json``).
"""

from __future__ import annotations

import sys
import time

import matplotlib.pyplot as plt
import numpy as np

from homogenize.coarse_grain import Gaussian, Grid, coarse_grain
from homogenize.fabric import anisotropy
from homogenize.field_io import write_hdf5, write_vtk
from homogenize.snapshot import Snapshot
from micro.cli import integer, run
from micro.dem.arrays import contact_arrays
from micro.scenes.jenike import JenikeCell, jenike_measurements
from studies.runner import headline, output_folder, parser, write_json
from studies.shear_band import prepared

#: the preparation friction (studies.shear_band's default): interior porosity about 0.17
MU_PREP = 0.1


def sheared_snapshots(particles, seed, snapshots, quick):
    """The packing prepared as :func:`studies.shear_band.prepared` does (filled below jamming,
    consolidated under the temporary law at MU_PREP, the real law with a fresh history),
    sheared past its peak, then ``snapshots`` snapshots 0.25 d of travel apart."""
    engine, geometry, _ = prepared(particles, seed, 1e-2 if quick else 1e-3, MU_PREP)
    cell = JenikeCell(engine.scene, geometry)
    d = geometry.diameter
    cell.travel(engine, (2.0 if quick else 4.0) * d)  # past the peak
    frames = []
    for _ in range(snapshots):
        cell.travel(engine, 0.25 * d)
        engine.advance(1, observe=True)
        frames.append(Snapshot(**contact_arrays(engine)))
    return engine, geometry, frames


def interior_shear_stress(fields, geometry):
    """Mean sigma_xy over the nodes inside the cell away from the walls by 2 d."""
    grid = fields.grid
    x = grid.origin[0] + grid.spacing[0] * np.arange(grid.shape[0])
    y = grid.origin[1] + grid.spacing[1] * np.arange(grid.shape[1])
    d = geometry.diameter
    xs = (x > 2 * d) & (x < geometry.width - 2 * d)
    ys = (y > 2 * d) & (y < geometry.y_gap + geometry.upper_height - 2 * d)
    stress = np.asarray(fields.stress)
    return float(np.mean(stress[np.ix_(xs, ys)][..., 0, 1]))


def plot_maps(fields, geometry, path):
    grid = fields.grid
    extent = [grid.origin[0], grid.origin[0] + grid.spacing[0] * (grid.shape[0] - 1),
              grid.origin[1], grid.origin[1] + grid.spacing[1] * (grid.shape[1] - 1)]
    stress = np.asarray(fields.stress)
    fabric = np.asarray(fields.fabric)
    aniso = np.zeros(grid.shape)
    for index in np.ndindex(*grid.shape):
        if np.trace(fabric[index]) > 0:
            aniso[index] = anisotropy(fabric[index]).magnitude
    maps = {"solid fraction": np.asarray(fields.solid_fraction),
            "sigma_yy [Pa]": stress[..., 1, 1], "shear stress -sigma_xy [Pa]": -stress[..., 0, 1],
            "fabric anisotropy": aniso, "spin [rad/s]": np.asarray(fields.spin),
            "excess rotation [rad/s]": np.asarray(fields.excess_rotation)}
    figure, axes = plt.subplots(2, 3, figsize=(13, 5.5), constrained_layout=True)
    for axis, (title, values) in zip(axes.ravel(), maps.items()):
        image = axis.imshow(np.asarray(values).T, origin="lower", extent=[e * 1e6 for e in extent],
                            aspect="equal", cmap="coolwarm" if "rotation" in title or "spin" in title
                            else "viridis")
        axis.axhline(geometry.y_gap * 1e6, color="w", lw=0.6, ls="--")
        axis.set_title(title, fontsize=9)
        axis.set_xlabel("x [um]")
        axis.set_ylabel("y [um]")
        figure.colorbar(image, ax=axis, shrink=0.8)
    figure.suptitle("Coarse-grained fields of the sheared Jenike cell (Gaussian w = d/2; "
                    "dashed: ring gap)", fontsize=10)
    figure.savefig(path, dpi=110)
    plt.close(figure)


def main(argv=None):
    arguments = parser("python -m studies.fields", __doc__.splitlines()[0], "results/fields")
    arguments.add_argument("--seed", type=integer(0), default=3,
                           help="packing seed")
    options = arguments.parse_args(argv)
    particles = 300 if options.quick else 1000
    start = time.perf_counter()
    engine, geometry, frames = sheared_snapshots(particles, options.seed,
                                                 3 if options.quick else 8, options.quick)
    simulate_seconds = time.perf_counter() - start
    d = geometry.diameter
    lid = jenike_measurements(engine, geometry).lid_height
    grid = Grid.from_bounds((0.0, 0.0), (geometry.width, lid), 0.25 * d)
    widths = (0.25, 0.5, 1.0, 2.0)
    plateau = []
    for factor in widths:
        t0 = time.perf_counter()
        fields = coarse_grain(frames, grid, Gaussian(factor * d))
        seconds = time.perf_counter() - t0
        plateau.append({"width_over_d": factor, "interior_sigma_xy": interior_shear_stress(
            fields, geometry), "seconds": seconds})
        if factor == 0.5:
            chosen = fields
    out = output_folder(options.out)   # only now: nothing is written if a run fails
    write_vtk(chosen, out / "fields.vti")
    write_hdf5(chosen, out / "fields.h5")
    plot_maps(chosen, geometry, out / "fields.png")
    figure, axis = plt.subplots(figsize=(5.5, 3.8), constrained_layout=True)
    axis.plot(widths, [-p["interior_sigma_xy"] for p in plateau], "o-")
    twin = axis.twinx()
    twin.plot(widths, [p["seconds"] for p in plateau], "s--", color="C1")
    axis.set_xlabel("coarse-graining width w / d")
    axis.set_ylabel("interior shear stress -sigma_xy [Pa]")
    twin.set_ylabel("wall time per coarse-graining [s]", color="C1")
    axis.set_title("Stress plateau in the coarse-graining width", fontsize=10)
    figure.savefig(out / "fields_width.png", dpi=120)
    plt.close(figure)
    result = {"particles": particles, "snapshots": len(frames), "grid_shape": grid.shape,
              "plateau": plateau, "simulate_seconds": simulate_seconds,
              "wall_seconds": time.perf_counter() - start, "scaling": geometry.scaling.to_dict()}
    write_json(out / "fields.json", result)
    for p in plateau:
        print(f"w = {p['width_over_d']:.2f} d: interior -sigma_xy = "
              f"{-p['interior_sigma_xy']:.0f} Pa ({p['seconds']:.2f} s)")
    print(f"wrote {out}/fields.vti, fields.h5, fields.png, fields_width.png, fields.json")
    headline({"plateau": [-p["interior_sigma_xy"] for p in plateau],
              "seconds": [p["seconds"] for p in plateau]})
    return result


if __name__ == "__main__":
    sys.exit(run(main, "python -m studies.fields"))
