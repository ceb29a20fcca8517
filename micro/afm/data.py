"""AFM pull-off data: a validated container, the noise model and the synthetic generator.

Noise model (documented once, used by the generator, the tests and the benchmark). Real AFM
pull-off forces scatter more at higher force: each measured value is::

    pull_off_measured = pull_off_true (1 + relative z1) + absolute z2
    preload_measured  = preload_true (1 + preload_relative z3)

with z1, z2, z3 independent standard normal numbers, ``relative`` a few percent to tens of
percent, ``absolute`` a small force floor [N] (thermal noise of the cantilever) and
``preload_relative`` the calibration scatter of the applied load. The standard deviations are
sigma_pull = sqrt((relative pull_off_true)^2 + absolute^2) and
sigma_preload = preload_relative preload_true.

Magnitude bounds (SI, after unit conversion). A force above ``MAX_FORCE`` = 1 N is an error
(:class:`PullOffData` refuses it: it is no AFM pull-off and would overflow the fit's linear
algebra). Pull-off forces and non-zero preloads outside [``MIN_PLAUSIBLE_FORCE``,
``MAX_PLAUSIBLE_FORCE``] = [1 pN, 1 mN], all-equal or all-zero pull-offs and all-equal preloads
are implausible, not wrong: :func:`micro.afm.io.plausibility_warnings` lists them and the CSV
reader issues each as an :class:`ImplausibleDataWarning`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from micro.contact.closed_form import pull_off_force
from micro.contact.parameters import LudingParameters
from micro.validation import ParameterError, finite_array, non_negative

# An AFM cantilever measures nN to uN; any force (preload, pull-off or uncertainty) above 1 N is
# no pull-off measurement but a wrong unit or a corrupt value, and 1e300-like values overflow
# the fit's linear algebra (LAPACK "SVD did not converge"): an error.
MAX_FORCE = 1.0  # [N]
# Plausible pull-off forces and non-zero preloads: below 1 pN is under the thermal noise of any
# cantilever (typically a header in nN over values written in N: 5e-9 nN = 5e-18 N), above 1 mN
# is beyond the range of AFM cantilevers (values in nN under a header in N). Outside: a warning.
MIN_PLAUSIBLE_FORCE = 1e-12  # [N]
MAX_PLAUSIBLE_FORCE = 1e-3  # [N]


class ImplausibleDataWarning(UserWarning):
    """Pull-off data that can be used but are probably wrong (a unit, a copied column); the
    message says which file, column and unit and what is implausible."""


def _check_at_most_max_force(name: str, values: np.ndarray) -> None:
    too_large = np.flatnonzero(np.abs(values) > MAX_FORCE)
    if too_large.size:
        raise ParameterError(f"{name}[{too_large[0]}]", float(values[too_large[0]]),
                             f"<= {MAX_FORCE:g} N (an AFM force above 1 N is no pull-off "
                             f"measurement)")


@dataclass(frozen=True)
class PullOffData:
    """Pull-off force against preload of one particle pair (or one particle type).

    ``preload`` F_N and ``pull_off`` |f_pull| are positive magnitudes [N]; the optional
    ``*_sigma`` arrays are their standard uncertainties [N] (> 0). Every value is finite and
    at most ``MAX_FORCE`` = 1 N (ParameterError otherwise).
    """

    preload: np.ndarray
    pull_off: np.ndarray
    preload_sigma: np.ndarray | None = None
    pull_off_sigma: np.ndarray | None = None

    def __post_init__(self):
        preload = finite_array("preload", self.preload)
        pull_off = finite_array("pull_off", self.pull_off)
        if preload.shape != pull_off.shape:
            raise ParameterError("pull_off", f"array of length {pull_off.size}",
                                 f"as long as preload ({preload.size} points)")
        for name, values in (("preload", preload), ("pull_off", pull_off)):
            negative = np.flatnonzero(values < 0)
            if negative.size:
                raise ParameterError(f"{name}[{negative[0]}]", float(values[negative[0]]),
                                     ">= 0 (a magnitude in N)")
            _check_at_most_max_force(name, values)
        object.__setattr__(self, "preload", preload)
        object.__setattr__(self, "pull_off", pull_off)
        for name in ("preload_sigma", "pull_off_sigma"):
            values = getattr(self, name)
            if values is None:
                continue
            values = finite_array(name, values)
            if values.shape != preload.shape:
                raise ParameterError(name, f"array of length {values.size}",
                                     f"as long as preload ({preload.size} points)")
            bad = np.flatnonzero(values <= 0)
            if bad.size:
                raise ParameterError(f"{name}[{bad[0]}]", float(values[bad[0]]),
                                     "> 0 (a standard uncertainty in N)")
            _check_at_most_max_force(name, values)
            object.__setattr__(self, name, values)
        if self.preload_sigma is not None and self.pull_off_sigma is None:
            raise ParameterError("pull_off_sigma", None,
                                 "given when preload_sigma is given (errors in both variables)")

    def __len__(self) -> int:
        return int(self.preload.size)


@dataclass(frozen=True)
class NoiseModel:
    """AFM scatter: relative and absolute pull-off noise, relative preload noise (module doc)."""

    relative: float = 0.1
    absolute: float = 5e-10
    preload_relative: float = 0.0

    def __post_init__(self):
        non_negative("relative", self.relative)
        non_negative("absolute", self.absolute)
        non_negative("preload_relative", self.preload_relative)

    def pull_off_sigma(self, pull_off_true):
        return np.sqrt((self.relative * np.asarray(pull_off_true)) ** 2 + self.absolute**2)

    def preload_sigma(self, preload_true):
        return self.preload_relative * np.asarray(preload_true)


def synthetic_pull_off(params: LudingParameters, preload, noise: NoiseModel, *, seed,
                       a12: float | None = None, with_sigma: bool = False) -> PullOffData:
    """Synthetic AFM pull-off data from the closed form of the law plus the noise model.

    Parameters
    ----------
    params : LudingParameters
        The true contact law.
    preload : array_like [N]
        True preloads F_N.
    noise : NoiseModel
    seed : int or numpy Generator
        Makes the data reproducible.
    a12 : float [m], optional
        Needed when params.phi_f is given.
    with_sigma : bool
        Attach the noise model's standard deviations as per-point uncertainties.
    """
    rng = np.random.default_rng(seed)
    preload = finite_array("preload", preload)
    truth = pull_off_force(params, preload, a12)
    z1, z2, z3 = rng.standard_normal((3, preload.size))
    measured_pull_off = truth * (1 + noise.relative * z1) + noise.absolute * z2
    measured_preload = preload * (1 + noise.preload_relative * z3)
    pull_off_sigma = preload_sigma = None
    if with_sigma:
        pull_off_sigma = noise.pull_off_sigma(truth)
        if noise.preload_relative > 0:
            preload_sigma = noise.preload_sigma(preload)
    return PullOffData(np.abs(measured_preload), np.abs(measured_pull_off),
                       preload_sigma, pull_off_sigma)
