"""Statistics of a correlated time series of a DEM run (docs/physics.md section 8, "Noise-aware
steady state"): the integrated autocorrelation time, block means and a least-squares trend of
the block means with its standard error.

A stress record of a sheared packing is strongly autocorrelated: successive samples a small
strain apart are not independent, so the scatter of single samples says nothing about the
error of a mean or a slope. Block means over blocks of ``4 tau_int`` samples (``tau_int`` the
integrated autocorrelation time in samples) are close to independent; their mean, their
standard error and the slope of a line through them are then honest estimates. Block length
measured on stationary AR(1) records of 1,000 samples (300 each, correlation 1, 10 and 30
samples): a 95 % trend test on the last 500 samples rejects 10, 6 and 8 % of them with blocks
of 4 tau_int, against 12, 13 and 15 % with 2 tau_int (whose means are still correlated, so the
standard error is too small) and 7, 10 and 55 % with 10 tau_int (too few blocks).

* ``integrated_autocorrelation_time(x)``: tau_int = 1/2 + sum_{k=1..M} rho_k [samples], rho the
  sample autocorrelation (from numpy's FFT), M chosen by Sokal's automatic window (the smallest
  M with M >= c tau_int(M), c = 5). An uncorrelated series has tau_int = 1/2.
* ``block_means(values, block)``: means of consecutive blocks of ``block`` samples, the
  blocks aligned to the *end* of the record (the first ``n mod block`` samples are dropped).
* ``trend(x, y)``: the least-squares line y = a + b x through the block means of x and y
  (scipy.stats.linregress), with the standard error of b from the scatter of the block means
  about the line, the mean of y and its standard error, and the Student-t quantile for a
  two-sided ``confidence`` interval with n_blocks - 2 degrees of freedom.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import stats

from micro.validation import ParameterError, finite_array, in_range

#: Sokal's window constant: sum the autocorrelation up to M >= SOKAL_C tau_int
SOKAL_C = 5.0
#: samples per block in units of tau_int (module docstring)
BLOCK_TAUS = 4.0


def integrated_autocorrelation_time(values) -> float:
    """tau_int [samples] of a 1-D series (module docstring); 0.5 for fewer than 4 samples or a
    constant series."""
    x = finite_array("values", values, ndim=1)
    n = x.size
    if n < 4:
        return 0.5
    x = x - x.mean()
    variance = float(x @ x) / n
    if variance <= 0.0:
        return 0.5
    size = 1 << (2 * n - 1).bit_length()
    spectrum = np.fft.rfft(x, size)
    rho = np.fft.irfft(spectrum * np.conj(spectrum), size)[:n] / (variance * n)
    tau = 0.5
    for lag in range(1, n):
        tau += float(rho[lag])
        if lag >= SOKAL_C * tau:
            break
    return max(tau, 0.5)


def block_length(*series) -> int:
    """Samples per block: ceil(BLOCK_TAUS tau_int) of the most correlated of ``series``
    (>= 1)."""
    tau = max(integrated_autocorrelation_time(s) for s in series)
    return max(1, int(math.ceil(BLOCK_TAUS * tau)))


def block_means(values, block: int) -> np.ndarray:
    """Means of consecutive blocks of ``block`` samples, aligned to the end of ``values``."""
    x = finite_array("values", values, ndim=1)
    if not isinstance(block, (int, np.integer)) or block < 1:
        raise ParameterError("block", block, "an int >= 1")
    count = x.size // block
    if count < 1:
        raise ParameterError("block", block, f"<= the record's {x.size} samples")
    return x[x.size - count * block:].reshape(count, block).mean(axis=1)


@dataclass(frozen=True)
class Trend:
    """Line y = intercept + slope x through ``blocks`` block means of ``block`` samples:
    slope [y/x] and its standard error, the mean of y and its standard error, and ``t`` the
    Student-t quantile of the interval (blocks - 2 degrees of freedom)."""

    slope: float
    slope_error: float
    mean: float
    mean_error: float
    blocks: int
    block: int
    t: float


def trend(x, y, *, block: int | None = None, confidence: float = 0.95) -> Trend:
    """:class:`Trend` of ``y`` against ``x`` from block means (module docstring); ``block``
    samples per block (default: :func:`block_length` of y). Needs >= 3 blocks."""
    x = finite_array("x", x, ndim=1)
    y = finite_array("y", y, ndim=1)
    if x.size != y.size:
        raise ParameterError("y", f"{y.size} samples", f"as many as x ({x.size})")
    in_range("confidence", confidence, 0.5, 0.999)
    block = block_length(y) if block is None else block
    bx, by = block_means(x, block), block_means(y, block)
    if by.size < 3:
        raise ParameterError("x", f"a record of {y.size} samples",
                             f"at least 3 blocks of {block} samples (tau_int of the record)")
    fit = stats.linregress(bx, by)
    t = float(stats.t.ppf(0.5 + 0.5 * confidence, by.size - 2))
    return Trend(slope=float(fit.slope), slope_error=float(fit.stderr), mean=float(by.mean()),
                 mean_error=float(by.std(ddof=1) / math.sqrt(by.size)), blocks=int(by.size),
                 block=int(block), t=t)
