"""Gain tuning, FMU export and the benchmark from Python: what `hyservo tune`, `hyservo
export-fmu` and `hyservo benchmark` compute, with the same library calls."""
import json
import os

from . import Scenario, _hyservo, _scenario


class TuneResult:
    """A tuning run: .summary (what tune.json holds: settings, the optimiser's stop, the gains
    before and after, both evaluations), .gains ({gain: value} after, as the file writes them),
    .found_feasible, and .scenario: the tuned Scenario (the file's text with the controller's
    gains replaced, renamed with "-tuned" and a comment saying how; the other overrides kept),
    or None when no gains met every constraint or the controller is a Python class (then
    `class Tuned(MyController): gains = {**MyController.gains, **result.gains}` runs them)."""

    def __init__(self, summary, scenario):
        self.summary = json.loads(summary)
        self.scenario = scenario
        self.found_feasible = bool(self.summary["found_feasible"])
        self.gains = {name: g["after"] for name, g in self.summary["gains"].items()}

    def __repr__(self):
        return "<hyservo.TuneResult %s: %s>" % (
            self.summary["controller"], "feasible" if self.found_feasible else "infeasible")


def tune(scenario, controller, objective="max", samples=0, seed=None, max_evaluations=None,
         max_variation_per_u_sat=20.0, require_lambda_pd=True, min_phase_margin_deg=None,
         min_gain_margin_dB=None, max_peak_sensitivity=None, threads=0, allow_saturation=False):
    """Tunes a controller's gains as `hyservo tune` does (NLopt COBYLA on the scenario's plant plus
    `samples` draws of its [uncertainty] with `seed`, default 1001): objective "max" (max over
    the set of max|z1|) or "rms", |u_cmd| <= u_sat, TV(u_cmd)/s <= max_variation_per_u_sat x
    u_sat, SRISE's Lambda of (20) positive definite unless require_lambda_pd=False, and the margin
    constraints when given; allow_saturation=True drops |u_cmd| <= u_sat. `controller` is a
    registered name or a hyservo.Controller (or VectorController) subclass that declares `gains`,
    searched from its defaults (each run's instance its own). Returns a TuneResult; a bad option
    raises ValueError."""
    from . import Controller, VectorController
    from .studies import _registered_controllers
    s = _scenario(scenario, "tune")
    python_class = isinstance(controller, type) and issubclass(controller,
                                                               (Controller, VectorController))
    if python_class and not controller.gains:
        raise TypeError("tune: %s declares no gains to tune: give the class a dict gains = "
                        "{name: default}" % controller.__name__)
    if not python_class and not isinstance(controller, str):
        raise TypeError("tune: controller is a registered name such as 'srise' or a "
                        "hyservo.Controller subclass with gains, not a %s" %
                        type(controller).__name__)
    name = controller.name if python_class else controller
    a = _hyservo.TuneArgs()
    a.controller, a.objective, a.samples = name, objective, int(samples)
    a.seed = None if seed is None else int(seed)
    a.max_evaluations = None if max_evaluations is None else int(max_evaluations)
    a.max_variation_per_u_sat = float(max_variation_per_u_sat)
    a.require_lambda_pd = bool(require_lambda_pd)
    a.allow_saturation = bool(allow_saturation)
    a.min_phase_margin_deg, a.min_gain_margin_dB = min_phase_margin_deg, min_gain_margin_dB
    a.max_peak_sensitivity, a.threads = max_peak_sensitivity, int(threads)
    how = "hyservo.tune(%s, %r, objective=%r, samples=%d, seed=%s%s)" % (
        s.source, name, objective, a.samples, "1001" if seed is None else int(seed),
        ", allow_saturation=True" if allow_saturation else "")
    with _registered_controllers([controller] if python_class else [], "tune"):
        if python_class:  # its table, the defaults, for the tuner to write the gains into
            text = s._text + "\n[controllers.%s]\n" % name
            run_on = Scenario(text, s._source)
            run_on._adopt(s._overrides)
        else:
            text, run_on = s._text, s
        summary, text = _hyservo.tune(run_on._parsed, text, s._source, a, how)
    tuned = None
    if text and not python_class:
        prefix = "controllers.%s." % controller
        tuned = Scenario(text, s._source, {k: v for k, v in s.overrides.items()
                                           if not k.startswith(prefix)})
    return TuneResult(summary, tuned)


def export_fmu(scenario, controller=None, plant=False, reference_inputs=False, out="fmu"):
    """Writes an FMI 2.0 co-simulation FMU of a built-in controller (its gains and the scenario's
    nominal model as parameters; reference_inputs: x1d and its derivatives as inputs) or of the
    scenario's plant (plant=True) into the folder `out`, as `hyservo export-fmu` does
    (docs/fmu.md); returns the FMU's path. A plugin's controller is refused (the FMU's binary does
    not load plugins)."""
    s = _scenario(scenario, "export_fmu")
    if s.overrides:
        raise ValueError("export_fmu: the FMU carries the scenario file's text; this scenario has "
                         "overrides (%s): write them into a file first" %
                         ", ".join(s.overrides))
    return _hyservo.export_fmu(s._text, s._source, controller or "", bool(plant),
                               bool(reference_inputs), os.fspath(out))


def benchmark(suite, controllers=None, out=None, threads=0, force=False):
    """Runs a benchmark suite file (docs/benchmark.md) into the folder `out` (default
    results/benchmark-<suite name>) as `hyservo benchmark` does, and returns its scorecard
    (scorecard.json as a dict, with "ran" and "kept": the steps run now and kept from an earlier
    start). `controllers` adds registered controllers (a plugin's: hyservo.load_plugin first) to
    every step; hyservo.Controller subclasses are registered under their name for the call and
    run in every step (a tuning step tunes the `gains` a class declares, and records a class
    without gains as not tuned). force=True
    redoes the steps whose inputs changed. Ctrl-C stops it after the step under way
    (KeyboardInterrupt); the same call goes on from there."""
    from .studies import _registered_controllers
    with _registered_controllers(controllers, "benchmark") as (names, _):
        if out is None:
            import re
            text = open(os.fspath(suite)).read()
            name = re.search(r'^name\s*=\s*"([^"]*)"', text, re.M)
            out = os.path.join("results", "benchmark-" + (name.group(1) if name else "suite"))
        card, ran, kept = _hyservo.benchmark(os.fspath(suite), names, os.fspath(out), int(threads),
                                            bool(force))
    result = json.loads(card)
    result["ran"], result["kept"] = ran, kept
    return result
