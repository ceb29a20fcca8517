"""The stresses on the Jenike cell's split plane read inside the packing: the Love-Weber stress
of a slab across the gap (:func:`homogenize.stress.contact_stress`), next to the wall-force
reading of :func:`micro.scenes.jenike_shear.split_plane_record`.

The slab is y_gap - h <= y <= y_gap + h (h = SLAB_HALF_HEIGHT mean diameters), drawn wider than
the cell in x so that it holds every contact of both rings whatever the ring offset u; its
averaging volume is that of the material inside it, 2 h W L_z (W wide in each ring), not the
box's (``homogenize.regions.Box(filled_measure=...)``). Each contact counts with the fraction of
its branch inside the slab, so (docs/homogenize.md, "Region rules")

    sigma_slab = (1 / (2 h W L_z)) sum_c w_c f_y,c l_y,c = (1 / 2h) int F_y(y) dy / (W L_z),
    tau_slab   = -(1 / (2 h W L_z)) sum_c w_c f_x,c l_y,c                                [Pa]

(f_c the force on i from j, l_c = x_i - x_j, compression positive; F(y) the force the material
below the horizontal plane y exerts on the material above it, wall contacts included with their
segment from the contact point to the disc centre): the mean over the slab's planes of the force
per cell cross-section W L_z, in the units of the wall-force reading sigma_split =
sum F_y / (W L_z). The two differ by what crosses the planes near y_gap through the rims (the
lower rim holds up upper-ring discs over the offset u, the upper rim presses lower-ring discs
down); with smooth ring walls in static balance every plane carries the lid force, so
sigma_slab = sigma_lid, which :func:`slab_stresses` lets a run check. The kinetic part of the
Love-Weber stress is left out: with the shear rate gamma_dot over the zone h_s it is of order
rho (gamma_dot h_s)^2 = I^2 (h_s / d)^2 sigma, below 1e-4 sigma at I = 1e-3 and h_s = 10 d.
"""

from __future__ import annotations

from homogenize.regions import Box
from homogenize.snapshot import Snapshot
from homogenize.stress import contact_stress
from micro.dem.arrays import contact_arrays
from micro.scenes.jenike import JenikeGeometry, jenike_measurements

#: half the slab's height [mean diameters]. The normal stress does not depend on it, the shear
#: stress does: the upper ring's side walls push the packing in x over their whole height, so
#: the x force across a plane falls off from the split plane towards lid and bottom, and a
#: thicker slab averages planes that carry less (300 discs, kc = 8e8 N/m law, 3 kPa, mean over
#: u = 1-2 d: tau_slab / tau_split = 0.985, 0.965, 0.87, 0.80 at h = 0.25, 0.5, 1, 2 d;
#: sigma_slab / sigma_lid = 0.997 at every h)
SLAB_HALF_HEIGHT = 0.5


def slab_stresses(engine, geometry: JenikeGeometry,
                  half_height_diameters: float = SLAB_HALF_HEIGHT) -> dict:
    """{"tau_slab", "sigma_slab"} [Pa] of the slab y_gap +- h, h = ``half_height_diameters``
    d (module docstring), from the engine's last observed step."""
    h = half_height_diameters * geometry.diameter
    u = jenike_measurements(engine, geometry).shear_displacement
    w = geometry.width
    slab = Box((min(0.0, u) - w, geometry.y_gap - h), (max(w, w + u) + w, geometry.y_gap + h),
               filled_measure=2.0 * h * w)
    stress = contact_stress(Snapshot(**contact_arrays(engine)), slab)
    return {"tau_slab": -float(stress[0, 1]), "sigma_slab": float(stress[1, 1])}
