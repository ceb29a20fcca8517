"""The critical-state porosity of a law: the porosity a packing reaches and keeps in steady
simple shear at a given normal stress, whatever its start (docs/physics.md section 8,
"Critical-state porosity").

Procedure (:func:`critical_state_porosity`), on a stress-controlled periodic cell
(:class:`micro.scenes.periodic_shear.ShearCell`, height servo at sigma):

1. shear in chunks of ``chunk_strain`` until :func:`micro.scenes.protocol.critical_state`
   finds tau **and** the cell height without a significant trend over the last
   ``detection_window`` of strain (block means, noise-aware; at least ``min_strain``), at most
   ``max_strain``;
2. then shear a further ``measure_strain`` (extended while the stretch holds fewer than
   ``min_blocks`` independent blocks of porosity, up to MEASURE_EXTENSION times it) and take
   the mean 2D porosity over that stretch,
   eps = 1 - sum(pi r^2) / (L_x L_y), with the standard error of its block means
   (:func:`micro.scenes.series_statistics.trend`, blocks of 4 tau_int) and a Student-t
   interval (n_blocks - 2 degrees of freedom, the trend's: slightly wide); the stretch's trend
   of eps is reported too.

The measurement window follows the detection instead of re-using it: a window chosen because
it looked flat is biased towards the samples that happened to look flat. A start denser than
the critical state dilates to it and a looser one compacts, so eps_cs from a dense and a loose
start agreeing within their intervals is the check that the state is the law's, not the
start's. A run that does not reach a critical state within ``max_strain`` is a result
(``reached`` False, with the detection's reason), not an error. SI units; strain [-].
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from micro.scenes.cell import ShearRecord
from micro.scenes.protocol import CriticalState, critical_state
from micro.scenes.series_statistics import trend
from micro.validation import ParameterError, in_range, positive

#: the measurement stretch is extended, chunk by chunk, up to this multiple of
#: ``measure_strain`` while its porosity has fewer than ``min_blocks`` independent blocks
MEASURE_EXTENSION = 3.0


@dataclass(frozen=True)
class CriticalPorosity:
    """Result of :func:`critical_state_porosity`: ``reached`` (False: ``porosity`` and its
    error are NaN and ``detection.reason`` says why), the mean porosity eps_cs [-] over the
    measurement stretch with its standard error and ``interval`` (nominal 95 % by default; it
    covered the true mean of 87.5 % of 200 synthetic AR(1) records, the block standard error
    being about a tenth too small: tests/micro/scenes/test_critical_state.py), its drift
    (relative change over the stretch from the trend of the block means) and the number of
    blocks, the porosity at the start of the shear, the strain [-] at which the critical state
    was detected, the detection itself, the whole record (strain, tau, sigma [Pa], height
    [m]; extras: porosity) and a ``note`` when the measurement stretch, extended up to
    MEASURE_EXTENSION times ``measure_strain``, still held fewer than ``min_blocks``
    independent blocks (fewer than 3: the plain mean, no error)."""

    reached: bool
    porosity: float
    porosity_error: float
    interval: tuple[float, float]
    drift: float
    blocks: int
    start_porosity: float
    detected_strain: float
    detection: CriticalState
    record: ShearRecord = field(repr=False)
    note: str = ""


def periodic_porosity(engine, height) -> np.ndarray:
    """eps = 1 - sum(pi r^2) / (L_x h) [-] of a periodic cell of width L_x (the engine's box)
    for the height(s) h [m]."""
    solid = float(np.pi * np.sum(engine.state.radius**2))
    return 1.0 - solid / (float(engine.state.box_length[0]) * np.asarray(height, dtype=float))


def shear_to_critical_state(cell, engine, *, max_strain: float, chunk_strain: float,
                            samples_per_chunk: int, window: float, min_strain: float,
                            min_blocks: int, confidence: float = 0.95):
    """Shear ``engine`` (of ``cell``, advanced in place) in chunks of ``chunk_strain`` until
    :func:`micro.scenes.protocol.critical_state` of the whole record (tau and height, its last
    ``window`` of strain) is reached, or the strain sheared is at least ``max_strain``.
    Returns (the chunks' :class:`~micro.scenes.cell.ShearRecord` list, the last detection,
    the strain sheared)."""
    records: list[ShearRecord] = []
    sheared = 0.0
    while True:
        records.append(cell.shear(engine, chunk_strain, samples_per_chunk))
        sheared += chunk_strain
        record = ShearRecord.concatenate(records)
        detection = critical_state(record.strain - record.strain[0], record.tau, record.height,
                                   window=window, min_strain=min_strain,
                                   min_blocks=min_blocks, confidence=confidence)
        if detection.reached or sheared >= max_strain:
            return records, detection, sheared


def critical_state_porosity(cell, engine, *, max_strain: float = 6.0,
                            chunk_strain: float = 0.1, samples_per_chunk: int = 50,
                            detection_window: float = 1.0, min_strain: float = 1.0,
                            measure_strain: float = 3.0, min_blocks: int = 5,
                            confidence: float = 0.95) -> CriticalPorosity:
    """Shear ``engine`` (a state of the periodic ``cell``, at the cell's rate and stress) to a
    critical state and measure its porosity (module docstring). ``engine`` is advanced in
    place."""
    positive("max_strain", max_strain)
    positive("chunk_strain", chunk_strain)
    positive("measure_strain", measure_strain)
    in_range("confidence", confidence, 0.5, 1.0, high_open=True)
    samples = int(positive("samples_per_chunk", samples_per_chunk))
    start = float(periodic_porosity(engine, engine.state.box_length[1]))
    records, detection, _ = shear_to_critical_state(
        cell, engine, max_strain=max_strain, chunk_strain=chunk_strain,
        samples_per_chunk=samples, window=detection_window, min_strain=min_strain,
        min_blocks=min_blocks, confidence=confidence)
    record = ShearRecord.concatenate(records)
    detected = float(record.strain[-1] - record.strain[0])
    if not detection.reached:
        return CriticalPorosity(False, math.nan, math.nan, (math.nan, math.nan), math.nan, 0,
                                start, detected, detection,
                                _with_porosity(record, engine))
    measured = 0.0
    chunks = []
    line = None
    while line is None or (line.blocks < min_blocks
                           and measured < MEASURE_EXTENSION * measure_strain - 1e-12):
        chunks.append(cell.shear(engine, chunk_strain, samples))
        measured += chunk_strain
        if measured < measure_strain - 1e-12:
            continue
        window = ShearRecord.concatenate(chunks)
        porosity = periodic_porosity(engine, window.height)
        try:
            line = trend(window.strain, porosity, confidence=confidence)
        except ParameterError:      # fewer than 3 blocks of 4 tau_int: shear on
            line = None
            if measured >= MEASURE_EXTENSION * measure_strain - 1e-12:
                break
    whole = _with_porosity(ShearRecord.concatenate(records + chunks), engine)
    if line is None:
        return CriticalPorosity(True, float(porosity.mean()), math.nan, (math.nan, math.nan),
                                math.nan, 0, start, detected, detection, whole,
                                note=f"fewer than 3 independent blocks of porosity in "
                                     f"{measured:.3g} strain: no standard error")
    half = line.t * line.mean_error
    note = "" if line.blocks >= min_blocks else (
        f"{line.blocks} independent blocks of porosity < {min_blocks} in {measured:.3g} strain")
    return CriticalPorosity(
        True, float(line.mean), float(line.mean_error), (line.mean - half, line.mean + half),
        float(line.slope * measured / line.mean), int(line.blocks), start, detected,
        detection, whole, note=note)


def _with_porosity(record: ShearRecord, engine) -> ShearRecord:
    porosity = periodic_porosity(engine, record.height)
    return ShearRecord(record.strain, record.tau, record.sigma, record.height,
                       {**record.extras, "porosity": porosity})
