"""hyservo from Python: scenarios, runs, batches, Monte Carlo studies and the theory checks of the
C++ library, with results as numpy arrays, and controllers written in Python run by the same
simulator. Names are the C++ library's and summary.json's; every quantity is in SI units with the
unit in its name (z1_m, u_cmd_V, time_s). docs/python.md has the guide.

    import hyservo
    s = hyservo.load_scenario("scenarios/consistent-case1.toml")
    r = hyservo.simulate(s, "srise")
    r.time_s, r["z1_m"], r.metrics["max_abs_error_m"]
"""
import json
import math
import os
import tomllib

import numpy as np

from . import _hyservo
from ._data import data_dir, scenario_path, shipped_scenarios
from .results import Result
from ._hyservo import Measurement, Reference, ScenarioError, load_plugin  # noqa: F401

__version__ = _hyservo.__version__
__all__ = ["Scenario", "Result", "Table", "MonteCarloResult", "Controller", "VectorController",
           "Measurement", "Reference", "ScenarioError", "load_scenario", "default_scenario",
           "simulate", "batch", "montecarlo", "merge", "check", "controllers", "plants",
           "metric_names", "load_plugin", "FrequencyResponse", "frequency_response",
           "Identification", "identify", "excite", "shipped_scenarios", "scenario_path",
           "data_dir", "tune", "TuneResult", "export_fmu", "benchmark"]


def _toml_value(v):
    """A Python value as TOML text (what `hyservo run --set KEY=VALUE` takes after the =)."""
    if isinstance(v, bool) or isinstance(v, np.bool_):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v)  # a TOML basic string: JSON's escapes are TOML's
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join("%s = %s" % (k, _toml_value(x)) for k, x in v.items()) + "}"
    raise TypeError("cannot write %r (%s) as a TOML value" % (v, type(v).__name__))


def _keyed(overrides, what):
    """{dotted key: value} as (key, TOML text) pairs; a key that is not a string is a TypeError
    naming it (it dumped the whole scenario)."""
    if not hasattr(overrides, "items"):
        raise TypeError("%s: overrides must be a dict {dotted key: value}, not a %s" %
                        (what, type(overrides).__name__))
    pairs = []
    for k, v in overrides.items():
        if not isinstance(k, str):
            raise TypeError("%s: override key %r is a %s; keys are dotted strings such as "
                            "'plant.mass_kg'" % (what, k, type(k).__name__))
        pairs.append((k, _toml_value(v)))
    return pairs


def _scenario(s, what):
    """`s` if it is a Scenario; a TypeError naming the call otherwise (it was an AttributeError)."""
    if not isinstance(s, Scenario):
        raise TypeError("%s: expected a hyservo.Scenario (hyservo.load_scenario(path)), not a %s" %
                        (what, type(s).__name__))
    return s


def _uniform_step(t, name, from_zero):
    """The step of uniformly spaced times t (ValueError otherwise)."""
    if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
        raise ValueError("%s: expected a 1-D array of two finite times or more" % name)
    step = (t[-1] - t[0]) / (t.size - 1)
    if not step > 0 or np.max(np.abs(t - (t[0] + step * np.arange(t.size)))) > 1e-6 * step:
        raise ValueError("%s: the samples must be uniformly spaced and increasing" % name)
    if from_zero and t[0] != 0.0:
        raise ValueError("%s: must start at 0 (it starts at %r)" % (name, float(t[0])))
    if t[0] < 0.0:
        raise ValueError("%s: must start at 0 or later" % name)
    return float(step)


def _samples(values, t, name):
    v = np.asarray(values, dtype=float)
    if v.shape != t.shape:
        raise ValueError("%s: %d values for %d times" % (name, v.size, t.size))
    return v


class Scenario:
    """A scenario file's text, the overrides applied to it, and the scenario they parse to.

    Values are read and set by the file's dotted keys: s["plant.mass_kg"],
    s["controllers.srise.k1"] = 60.0. Setting re-parses and re-validates the whole scenario, as if
    the value were written in the file (`hyservo run --set`); a bad value raises ScenarioError
    with the key, value and expected range, and leaves the scenario as it was.
    """

    def __init__(self, text, source, overrides=None):
        self._text = text
        self._source = source
        self._overrides = []
        self._parsed = None
        self._doc = None
        self._adopt(_keyed(overrides or {}, "Scenario"))

    def _adopt(self, pairs):
        parsed = _hyservo.parse(self._text, self._source, pairs)
        self._overrides, self._parsed, self._doc = pairs, parsed, None

    @property
    def name(self):
        return self._parsed.name

    @property
    def description(self):
        return self._parsed.description

    @property
    def source(self):
        """The file it came from (or <built-in consistent-case1>)."""
        return self._parsed.source

    @property
    def text(self):
        """The file's text, without the overrides."""
        return self._text

    @property
    def overrides(self):
        """The overrides as {dotted key: value} (numbers, strings, booleans, lists, dicts, as
        TOML reads the text applied), in the order applied."""
        return {k: tomllib.loads("v = " + v)["v"] for k, v in self._overrides}

    @property
    def controllers(self):
        """The controllers the scenario defines, in the registry's order."""
        return list(self._parsed.controllers)

    @property
    def plant_model(self):
        return self._parsed.plant_model

    @property
    def warnings(self):
        """Its plausibility warnings ("KEY = VALUE: REASON"), as the CLI prints them
        (docs/scenarios.md): values in range that are unlikely to be meant."""
        return list(self._parsed.warnings)

    @property
    def theta_nominal(self):
        """(theta1n, theta2n, theta3n) of the design model (7): V s^3/m, V s/m, V s^2/m."""
        return self._parsed.theta_nominal

    def _document(self):
        if self._doc is None:
            self._doc = json.loads(_hyservo.document(self._text, self._source, self._overrides))
        return self._doc

    def __getitem__(self, key):
        node = self._document()
        for part in key.split("."):
            if not isinstance(node, dict) or part not in node:
                node = None
                break
            node = node[part]
        if node is not None:
            return node
        field = _hyservo.key_field(key)
        if field is None:
            raise KeyError("%s: the scenario does not set '%s' and no table declares it "
                           "(`hyservo keys` lists them)" % (self.source, key))
        field = json.loads(field)
        if field["default"] is None:
            raise KeyError("%s: '%s' is not set (it has no default)" % (self.source, key))
        return int(field["default"]) if field["kind"] == "integer" else field["default"]

    def __setitem__(self, key, value):
        pairs = [(k, v) for k, v in self._overrides if k != key] + [(key, _toml_value(value))]
        self._adopt(pairs)

    def __getstate__(self):
        # Pickled as what it is made of (text, source, overrides) and parsed again on loading, so
        # that a scenario goes to multiprocessing or Dask workers as a value, not a file path.
        return {"text": self._text, "source": self._source, "overrides": self._overrides}

    def __setstate__(self, state):
        self._text, self._source = state["text"], state["source"]
        self._doc = None
        self._adopt(list(state["overrides"]))

    def with_overrides(self, overrides):
        """A copy with more values changed ({dotted key: value})."""
        s = Scenario(self._text, self._source)
        pairs = dict(self._overrides)
        pairs.update(dict(_keyed(overrides, "with_overrides")))
        s._adopt(list(pairs.items()))
        return s

    def with_reference(self, time_s, x_m, v_m_per_s=None, a_m_per_s2=None, j_m_per_s3=None):
        """A copy whose reference x1d is given at the samples `time_s` (uniformly spaced from 0 to
        at least the horizon) as numpy arrays: [trajectory] type "samples" (docs/scenarios.md),
        the derivatives not given computed from x_m, degree-7 Hermite between samples."""
        t = np.asarray(time_s, dtype=float)
        table = {"type": "samples", "step_s": _uniform_step(t, "time_s", from_zero=True),
                 "x_m": _samples(x_m, t, "x_m")}
        for key, v in (("v_m_per_s", v_m_per_s), ("a_m_per_s2", a_m_per_s2),
                       ("j_m_per_s3", j_m_per_s3)):
            if v is not None:
                table[key] = _samples(v, t, key)
        return self.with_overrides({"trajectory": table})

    def with_force(self, time_s, f_N, scale=1.0):
        """A copy whose external force f is given at the samples `time_s` (uniformly spaced, from
        0 or later) as numpy arrays, linear between them and 0 outside: [[disturbance]] type
        "samples", replacing the scenario's disturbance."""
        t = np.asarray(time_s, dtype=float)
        table = {"type": "samples", "step_s": _uniform_step(t, "time_s", from_zero=False),
                 "start_s": float(t[0]), "f_N": _samples(f_N, t, "f_N"), "scale": float(scale)}
        return self.with_overrides({"disturbance": [table]})

    def __repr__(self):
        return "<hyservo.Scenario %s from %s, %d override(s), controllers %s>" % (
            self.name, self.source, len(self._overrides), ",".join(self.controllers))


def load_scenario(path, overrides=None):
    """Reads a scenario file, or a shipped scenario by its name ("robust-case1": a name without a
    folder that is no file here; shipped_scenarios() lists them); `overrides` {dotted key: value}
    are applied before validation. Raises ScenarioError (file, line, key, value, expected range)
    for a bad file, OSError when it cannot be read."""
    path = os.fspath(path)
    if os.sep not in path and not os.path.exists(path) and \
            path.removesuffix(".toml") in shipped_scenarios():
        path = str(scenario_path(path))
    ok, data = _hyservo.read_scenario_file(path)
    if not ok:
        why = data.decode("utf-8", "replace")
        if why.startswith("cannot open"):
            open(path, "rb").close()  # raises the OSError that says why
        raise ScenarioError("%s: %s" % (path, why))
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ScenarioError("%s: not UTF-8 text (byte %d)" % (path, e.start)) from None
    return Scenario(text, path, overrides)


def default_scenario(overrides=None):
    """The built-in consistent Case 1 (what `hyservo run` runs with no file)."""
    return Scenario(_hyservo.default_scenario_text(), "<built-in consistent-case1>", overrides)


class Controller:
    """A controller written in Python, run by the C++ simulator once a period.

    Subclass it and define step(self, y, ref) -> float, the command u_cmd [V] (before the
    actuator limit), from y (a Measurement: x1_m, x2_m_per_s, x3_m_per_s2, pL_Pa, p1_Pa, p2_Pa,
    u_applied_V) and ref (a Reference: x_m, v_m_per_s, a_m_per_s2, j_m_per_s3); reset(self) is
    called before every run. To record internal signals, list their names in `internal_names`
    and return their values from internals(self) (called after each step). `name` names the
    run's result (it must not be a registered C++ controller's name).

    To make gains settable from a scenario and tunable, declare them in `gains`, {name: default}
    (each a number >= 0, searched on a log scale as the built-in gains are): in a study (batch,
    montecarlo, tune, benchmark) each run's instance gets `self.gains`, the values of the
    scenario's [controllers.<name>] table, the defaults where it gives none; an instance made by
    hand reads the class's own dict. hyservo.tune(scenario, MyController) tunes them.
    """

    name = "python"
    internal_names = ()
    gains = {}

    def reset(self):
        pass

    def step(self, y, ref):
        raise NotImplementedError("hyservo.Controller subclasses define step(self, y, ref)")

    def internals(self):
        return ()


class VectorController:
    """A controller written with numpy for many runs at once, for batch and Monte Carlo studies:
    one call a period for a whole group of runs instead of one per run.

    Subclass it and define reset(self, n) (called once, for the n runs of a group) and
    step(self, y, ref) -> the n commands u_cmd [V] as a numpy array, where y has the Measurement's
    fields as numpy arrays of n values (y.x1_m[i] is run i's; the arrays are refilled every
    period: copy what you keep) and ref is the group's Reference (one trajectory for all). Keep
    each run's state in arrays of n. Given as a class to hyservo.batch or hyservo.montecarlo
    (controllers=["srise", MyVectorPd]); a study with one advances its samples in groups of
    `samples_together` (128 unless told). `name` names the results (not a registered C++ name).
    `gains` as Controller's: the instance gets the group's values (a group of runs whose gains
    differ, as a batch over a gain makes, is stepped one run a group).
    """

    name = "python_vector"
    gains = {}

    def reset(self, n):
        pass

    def step(self, y, ref):
        raise NotImplementedError("hyservo.VectorController subclasses define step(self, y, ref)")


def simulate(scenario, controller, record_every=1, sample=None, seed=None):
    """Runs one controller (a registered name such as "srise", or a Controller instance) on the
    scenario's true plant, as `hyservo run` does, and returns a Result. With `sample` K, on the
    true plant of the Monte Carlo study's sample K (of `seed`, default the scenario's
    [uncertainty] seed): `hyservo run --sample K --seed S`, the run behind samples.csv's row.
    Ctrl-C interrupts it (KeyboardInterrupt)."""
    scenario = _scenario(scenario, "simulate")
    return Result(_hyservo.simulate(scenario._parsed, controller, int(record_every),
                                    None if sample is None else int(sample),
                                    None if seed is None else int(seed)))


def check(scenario, identity=True):
    """The paper's conditions on the scenario, as `hyservo check --json` reports them: (13),
    c1..c5 (15), Lambda (20) and its analytic bounds, (17), the identity (22) (skipped with
    identity=False: it runs the loop at three periods), the PD search."""
    scenario = _scenario(scenario, "check")
    return json.loads(_hyservo.check(scenario._parsed, bool(identity)))


def controllers():
    """The registered controllers with their fields (`hyservo controllers --json`)."""
    return json.loads(_hyservo.controllers())


def plants():
    """The registered plant models with their fields (`hyservo plants --json`)."""
    return json.loads(_hyservo.plants())


def metric_names():
    """The metrics of a run, in summary.json's order."""
    return list(_hyservo.metric_names())


from .analysis import FrequencyResponse, frequency_response  # noqa: E402  (uses _scenario)
from .identification import Identification, excite, identify  # noqa: E402, F401
from .studies import MonteCarloResult, Table, batch, merge, montecarlo  # noqa: E402, F401
from .tools import TuneResult, benchmark, export_fmu, tune  # noqa: E402, F401


def __dir__():
    """dir(hyservo): the public names (__all__) and the submodules meant for use, not the modules
    the package imports for itself (json, np, os, ...)."""
    return sorted(__all__ + ["__version__", "cluster"])
