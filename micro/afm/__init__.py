"""From AFM-style measurements to contact parameters: pull-off data, the noise model and
synthetic data, CSV input/output, the pull-off fit (f0, kc, kappa with intervals) and the
analysis of force-distance curves."""

from micro.afm.curves import (ContactPoint, CurveAnalysis, CurveSetAnalysis, ForceCurve,
                              ForceCurveError, analyse_force_curve, analyse_force_curves,
                              contact_point, synthetic_force_curve)
from micro.afm.data import NoiseModel, PullOffData, synthetic_pull_off
from micro.afm.fit import AdhesionFitError, PullOffFit, fit_pull_off, kc_from_kappa
from micro.afm.io import AFMDataError, parse_pull_off_csv, read_pull_off_csv, write_pull_off_csv
from micro.afm.sample import load_sample

__all__ = [
    "AFMDataError", "AdhesionFitError", "ContactPoint", "CurveAnalysis", "CurveSetAnalysis",
    "ForceCurve", "ForceCurveError", "NoiseModel", "PullOffData", "PullOffFit",
    "analyse_force_curve", "analyse_force_curves", "contact_point", "fit_pull_off", "kc_from_kappa", "load_sample",
    "parse_pull_off_csv", "read_pull_off_csv", "synthetic_force_curve", "synthetic_pull_off",
    "write_pull_off_csv",
]
