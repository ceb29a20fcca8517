"""Sign convention of the homogenize package: the one place where it is converted.

The toolkit uses the powder-mechanics convention: **compression positive** for
normal forces and stresses (docs/physics.md section 1). The Goldhirsch / Weinhart et al.
(2012, Granular Matter 14:289) coarse-graining formulas are written tension
positive,

    sigma_W = - sum_c f_ij (x) r_ij psi_ij(r) - sum_i m_i v'_i (x) v'_i phi(r - r_i),

with f_ij the force on i from j and r_ij = r_i - r_j. ``coarse_grain`` forms
exactly this sigma_W and converts it here, once. The Love-Weber region average
(``stress.py``) is written compression positive directly (docs/physics.md section 11),

    sigma = (1/V) [sum_c f_ij (x) r_ij + sum_i m_i v'_i (x) v'_i],

so a repulsive contact (f_ij along r_ij) adds a positive normal stress.
"""
from __future__ import annotations

import numpy as np

#: factor from a tension-positive (Goldhirsch/Weinhart) stress to compression positive
TENSION_TO_COMPRESSION = -1.0


def to_compression_positive(stress_tension_positive: np.ndarray) -> np.ndarray:
    """Convert a tension-positive stress [Pa] to the compression-positive convention."""
    return TENSION_TO_COMPRESSION * np.asarray(stress_tension_positive)
