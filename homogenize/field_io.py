"""Export coarse-grained fields: VTK image data (ParaView) and HDF5.

* VTK: ``write_vtk(fields, "cg.vti")`` writes a pyvista ``ImageData`` (XML .vti)
  with point data. Scalars as they are; vectors padded to 3 components (2D: z = 0);
  tensors as 9 components (row-major xx, xy, xz, yx, ...; 2D: z row and column 0).
  2D stress fields also get ``sigma_1``, ``sigma_2`` [Pa] and ``sigma_1_angle`` [deg].
* HDF5: ``write_hdf5(fields, "cg.h5")`` writes one dataset per field with the
  grid shape first (index order 'ij'), attribute ``units`` on each dataset, and
  the grid, kernel, thickness and sign convention as attributes of the group.
  ``read_hdf5`` returns them as a dict.
"""
from __future__ import annotations

import numpy as np

from .coarse_grain import CGFields, Gaussian

CONVENTION = "compression positive (stress); SI units"


def _point_array(arr: np.ndarray, grid_shape: tuple, dim: int) -> np.ndarray:
    """Flatten (*grid_shape, *comp) to (n_points, k) in VTK order (x fastest)."""
    npts = int(np.prod(grid_shape))
    comp = arr.shape[len(grid_shape):]
    if comp == (dim,) and dim == 2:          # vector -> 3 components
        arr = np.concatenate([arr, np.zeros(grid_shape + (1,))], axis=-1)
    elif comp == (dim, dim):                 # tensor -> 3 x 3 -> 9
        full = np.zeros(grid_shape + (3, 3))
        full[..., :dim, :dim] = arr
        arr = full.reshape(grid_shape + (9,))
    out = arr.reshape(npts, -1, order="F")
    return out[:, 0] if out.shape[1] == 1 else out


def _principal_2d(stress):
    sxx, syy, sxy = stress[..., 0, 0], stress[..., 1, 1], 0.5 * (stress[..., 0, 1] + stress[..., 1, 0])
    centre = 0.5 * (sxx + syy)
    radius = np.hypot(0.5 * (sxx - syy), sxy)
    angle = np.degrees(0.5 * np.arctan2(2 * sxy, sxx - syy))
    return centre + radius, centre - radius, angle


def to_pyvista(fields: CGFields):
    """The fields as a ``pyvista.ImageData`` with point data."""
    import pyvista as pv

    g = fields.grid
    shape = g.shape + (1,) * (3 - g.dim)
    image = pv.ImageData(dimensions=shape, spacing=tuple(g.spacing) + (1.0,) * (3 - g.dim),
                         origin=tuple(g.origin) + (0.0,) * (3 - g.dim))
    for name, arr in fields.items():
        image.point_data[name] = _point_array(np.asarray(arr, dtype=float), g.shape, g.dim)
    if g.dim == 2:
        s1, s2, ang = _principal_2d(fields.stress)
        for name, arr in (("sigma_1", s1), ("sigma_2", s2), ("sigma_1_angle", ang)):
            image.point_data[name] = _point_array(arr, g.shape, g.dim)
    return image


def write_vtk(fields: CGFields, path) -> str:
    """Write the fields as VTK XML image data (``.vti``; ParaView opens it). Returns the path."""
    path = str(path)
    if not path.endswith(".vti"):
        path += ".vti"
    to_pyvista(fields).save(path)
    return path


def write_hdf5(fields: CGFields, path, group: str = "coarse_grained") -> str:
    """Write the fields into ``group`` of an HDF5 file (appends to an existing file)."""
    import h5py

    g = fields.grid
    k = fields.kernel
    with h5py.File(path, "a") as f:
        if group in f:
            del f[group]
        grp = f.create_group(group)
        grp.attrs["origin"] = np.asarray(g.origin)
        grp.attrs["spacing"] = np.asarray(g.spacing)
        grp.attrs["shape"] = np.asarray(g.shape)
        grp.attrs["kernel"] = k.name
        grp.attrs["kernel_width"] = k.width if isinstance(k, Gaussian) else np.nan
        grp.attrs["kernel_cutoff"] = k.cutoff
        grp.attrs["thickness"] = np.nan if fields.thickness is None else fields.thickness
        grp.attrs["n_snapshots"] = fields.n_snapshots
        grp.attrs["convention"] = CONVENTION
        for name, arr in fields.items():
            ds = grp.create_dataset(name, data=np.asarray(arr, dtype=float), compression="gzip")
            ds.attrs["units"] = CGFields.UNITS[name]
    return str(path)


def read_hdf5(path, group: str = "coarse_grained") -> dict:
    """Read what ``write_hdf5`` wrote: {"attrs": {...}, name: array, ...}."""
    import h5py

    with h5py.File(path, "r") as f:
        grp = f[group]
        out = {"attrs": {key: (val.decode() if isinstance(val, bytes) else val)
                         for key, val in grp.attrs.items()}}
        for name in grp:
            out[name] = grp[name][()]
    return out
