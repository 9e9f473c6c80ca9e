"""Identification of the design model from a log (docs/identification.md): hyservo.identify and
hyservo.excite, the same estimators as `hyservo identify` and `hyservo excite`."""
import json

import numpy as np

from . import _hyservo
from . import _scenario


class Identification:
    """θ of the design model (5) identified from a log. `theta` (θ1, θ2, θ3) and
    `standard_error`, `interval` (the half-widths at `confidence`) and `correlation` (3 x 3) are
    the output error's; `theta_equation_error` the starting estimate (biased by noise on x1, no
    interval); `x1_model` the identified model's x1 at every sample; `fit_percent` the NRMSE fit;
    `residuals_white`, `residuals_independent`; `fragment` the scenario text (`[nominal]` and an
    `[uncertainty.plant]` box, None when θ gives no physical m, B, k_g: `no_fragment` says why);
    `summary` is identify.json's content."""

    def __init__(self, raw):
        self.summary = json.loads(raw["json"])
        oe = self.summary["output_error"]
        self.theta = np.array([oe["theta1_V_s3_per_m"], oe["theta2_V_s_per_m"],
                               oe["theta3_V_s2_per_m"]])
        self.standard_error = np.array(oe["standard_error"])
        self.interval = np.array(oe["interval_half_width"])
        self.correlation = np.array(oe["correlation"])
        ee = self.summary["equation_error"]
        self.theta_equation_error = np.array([ee["theta1_V_s3_per_m"], ee["theta2_V_s_per_m"],
                                              ee["theta3_V_s2_per_m"]])
        self.confidence = self.summary["confidence"]
        self.fit_percent = self.summary["nrmse_fit_percent"]
        self.residuals_white = self.summary["residuals_white"]
        self.residuals_independent = self.summary["residuals_independent_of_u"]
        self.x1_model = raw["x1_model"]
        self.x1_model.setflags(write=False)
        self.fragment = raw["fragment"]
        self.no_fragment = raw["no_fragment"]

    def __repr__(self):
        return "<hyservo.Identification theta=(%.6g, %.6g, %.6g), fit %.3f %%>" % (
            self.theta[0], self.theta[1], self.theta[2], self.fit_percent)


def _given(**options):
    """The options given (not None), by their field names."""
    return {k: v for k, v in options.items() if v is not None}


def identify(time, u, x1, scenario=None, filter_bandwidth_Hz=None, confidence=None,
             max_evaluations=None):
    """θ of (5) from a log: `time` (uniform, s), `u` (the valve command held over each period,
    V) and `x1` (the measured position at each time, m), as `hyservo identify LOG.csv` does; the
    options not given keep the defaults `hyservo identify --help` lists. `scenario` (default: the
    built-in consistent Case 1) gives the A, V_t, β_e and k_t that turn θ into the fragment's m,
    B and k_g. Returns an Identification; a bad log or option is a ValueError saying what."""
    from . import default_scenario
    s = default_scenario() if scenario is None else _scenario(scenario, "identify")
    given = _given(filter_bandwidth_Hz=filter_bandwidth_Hz, confidence=confidence,
                   max_evaluations=max_evaluations)
    return Identification(_hyservo.identify(time, u, x1, s._parsed, given))


def excite(scenario=None, signal=None, amplitude_V=None, duration_s=None, clock_periods=None,
           from_Hz=None, to_Hz=None, seed=None, respond=False, loaded=False):
    """An excitation at the scenario's controller period, as `hyservo excite` writes it (the
    options not given keep the defaults `hyservo excite --help` lists): a dict of numpy arrays
    `time`, `u`, and with `respond` the scenario's true plant's log `x1` (through its [sensors]),
    `pL`, `f` and `failure` (empty, or why the plant stopped early); unloaded unless `loaded`."""
    from . import default_scenario
    s = default_scenario() if scenario is None else _scenario(scenario, "excite")
    given = _given(signal=signal, amplitude_V=amplitude_V, duration_s=duration_s,
                   clock_periods=clock_periods, from_Hz=from_Hz, to_Hz=to_Hz, seed=seed)
    return _hyservo.excite(s._parsed, given, bool(respond), bool(loaded))
