"""The Python module against the CLI: the same runs give the same numbers, bitwise (run, batch,
montecarlo, check); a Python controller equals the same law in C++; bad input raises with the
CLI's messages (Ctrl-C and threads: test_interrupts.py). Run by ctest (python_module) with HYSERVO_BIN,
HYSERVO_SOURCE_DIR, HYSERVO_EXAMPLE_PLUGIN and PYTHONPATH=<build>/python set."""
import json
import os
import subprocess

import numpy as np
import pytest

import hyservo
from cli_env import BIN, CASE1, PLUGIN, ROBUST, SRC, cli, read_csv


def same_table(a, b):
    """The same columns, in order, with the same values (numbers bitwise, NaN for empty)."""
    assert a.columns == b.columns
    for c in a.columns:
        if isinstance(a[c], list):
            assert a[c] == b[c], c
        else:
            assert np.array_equal(a[c], b[c], equal_nan=True), c


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    cli("run", CASE1, "--controller", "srise,rise", "--set", "simulation.horizon_s=2",
        "--out", str(out / "r"), "--quiet")
    return out / "r"


def test_arrays_equal_the_cli_csv_bitwise(short_run):
    s = hyservo.load_scenario(CASE1, {"simulation.horizon_s": 2})
    for name in ("srise", "rise"):
        r = hyservo.simulate(s, name)
        csv = read_csv(short_run / (name + ".csv"))
        assert r.signals == csv.columns
        for sig in r.signals:
            assert np.array_equal(r[sig], csv[sig]), sig
        assert r.completed and r.failure is None


def test_metrics_equal_summary_json(short_run):
    summary = json.load(open(short_run / "summary.json"))
    s = hyservo.load_scenario(CASE1, {"simulation.horizon_s": 2})
    for name in ("srise", "rise"):
        r = hyservo.simulate(s, name)
        assert r.summary == summary["controllers"][name]
        assert set(r.metrics) == set(hyservo.metric_names())
        assert r.metrics["max_abs_error_m"] == summary["controllers"][name]["max_abs_error_m"]


def test_scenario_keys_read_and_set_through_the_declarations():
    s = hyservo.load_scenario(CASE1)
    assert s["plant.mass_kg"] == 30.0
    assert s["simulation.substeps"] == 0  # not in the file: the declared default
    assert isinstance(s["simulation.substeps"], int)
    s["controllers.srise.k1"] = 60.0
    assert s["controllers.srise.k1"] == 60.0
    assert s.overrides == {"controllers.srise.k1": 60.0}  # a value, not its TOML text
    t = s.with_overrides({"simulation.acceleration": "from_pressure",
                          "trajectory": {"type": "constant", "position_m": 0.01}})
    assert t.overrides["simulation.acceleration"] == "from_pressure"
    assert t.overrides["trajectory"] == {"type": "constant", "position_m": 0.01}
    with pytest.raises(hyservo.ScenarioError, match=r"plant.mass_kg = -1: out of range, "
                                                     r"expected > 0 kg"):
        s["plant.mass_kg"] = -1
    assert s["plant.mass_kg"] == 30.0  # unchanged after the refused value
    with pytest.raises(KeyError, match="no table declares it"):
        s["plant.mass_kgs"]
    with pytest.raises(hyservo.ScenarioError, match="mass_kgs"):
        s["plant.mass_kgs"] = 1.0


def test_a_scenario_pickles_as_its_text_and_overrides():
    import pickle
    from concurrent.futures import ProcessPoolExecutor
    s = hyservo.load_scenario(CASE1).with_overrides({"simulation.horizon_s": 0.5,
                                                      "controllers.srise.k1": 60.0})
    t = pickle.loads(pickle.dumps(s))
    assert (t.text, t.source, t.overrides, t.name) == (s.text, s.source, s.overrides, s.name)
    assert t["controllers.srise.k1"] == 60.0
    here = hyservo.simulate(s, "srise")
    with ProcessPoolExecutor(max_workers=1) as pool:  # the scenario crosses to another process
        there = pool.submit(hyservo.simulate, s, "srise").result()
    assert np.array_equal(here["z1_m"], there["z1_m"])
    assert here.metrics == there.metrics


def test_a_bad_file_raises_with_file_line_and_key(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(open(CASE1).read().replace("mass_kg = 30.0", "mass_kg = [30.0"))
    with pytest.raises(hyservo.ScenarioError, match=r"bad.toml:\d+:\d+: TOML syntax error"):
        hyservo.load_scenario(bad)
    bad.write_text(open(CASE1).read().replace("mass_kg = 30.0", "mass_kg = -30.0"))
    p = subprocess.run([BIN, "run", str(bad)], capture_output=True, text=True)
    with pytest.raises(hyservo.ScenarioError) as e:
        hyservo.load_scenario(str(bad))
    assert str(e.value) in p.stderr  # the CLI's message, word for word


def test_batch_equals_the_cli_batch_csv(tmp_path):
    out = tmp_path / "batch.csv"
    cli("batch", CASE1, "--grid", "plant.mass_kg=24,36", "--grid", "simulation.horizon_s=1",
        "--controller", "srise,pid", "--threads", "2", "--out", str(out))
    want = read_csv(out)
    got = hyservo.batch(hyservo.load_scenario(CASE1), {"plant.mass_kg": "24,36",
                                                        "simulation.horizon_s": [1]},
                        controllers=["srise", "pid"], threads=1)
    assert len(got) == 4
    same_table(got, want)


def test_montecarlo_equals_the_cli_files(tmp_path):
    cli("montecarlo", ROBUST, "--samples", "3", "--seed", "7", "--controller", "srise,arc",
        "--threads", "2", "--out", str(tmp_path / "mc"))
    mc = hyservo.montecarlo(hyservo.load_scenario(ROBUST), samples=3, seed=7,
                            controllers=["srise", "arc"], threads=1)
    assert mc.summary == json.load(open(tmp_path / "mc" / "montecarlo.json"))
    same_table(mc.samples, read_csv(tmp_path / "mc" / "samples.csv"))
    shard = hyservo.montecarlo(hyservo.load_scenario(ROBUST), samples=3, seed=7,
                               controllers=["srise"], shard="2/3")
    assert shard.summary is None and len(shard.samples) == 1
    with pytest.raises(hyservo.ScenarioError, match="no \\[uncertainty\\] table"):
        hyservo.montecarlo(hyservo.load_scenario(CASE1), samples=2)


def test_merge_of_shards_equals_the_whole_study(tmp_path):
    s = hyservo.load_scenario(ROBUST)
    args = dict(samples=5, seed=3, controllers=["srise", "pid"])
    whole = hyservo.montecarlo(s, **args)
    shards = [hyservo.montecarlo(s, shard="%d/3" % i, **args) for i in (1, 2, 3)]
    # In any order, as results or as their .partial dicts.
    merged = hyservo.merge([shards[2], shards[0].partial, shards[1]])
    assert merged.summary == whole.summary
    assert merged._partial_text == whole._partial_text
    same_table(merged.samples, whole.samples)
    # The CLI's shard files, merged here, give what `hyservo merge` writes.
    for i in (1, 2):
        cli("montecarlo", ROBUST, "--samples", "5", "--seed", "3", "--controller", "srise,pid",
            "--shard", "%d/2" % i, "--out", str(tmp_path / "shards"))
    cli("merge", str(tmp_path / "shards" / "partial-1-of-2.json"),
        str(tmp_path / "shards" / "partial-2-of-2.json"), "--out", str(tmp_path / "merged"))
    from_files = hyservo.merge(
        [tmp_path / "shards" / ("partial-%d-of-2.json" % i) for i in (1, 2)], scenario=s)
    assert from_files.summary == json.load(open(tmp_path / "merged" / "montecarlo.json"))
    same_table(from_files.samples, read_csv(tmp_path / "merged" / "samples.csv"))
    with pytest.raises(ValueError, match="a shard is missing"):
        hyservo.merge(shards[:2])
    with pytest.raises(ValueError, match="partial 2 belongs to another study"):
        hyservo.merge([shards[0], hyservo.montecarlo(s, shard="2/3", samples=5, seed=4,
                                                     controllers=["srise", "pid"]), shards[2]])
    (tmp_path / "notes.txt").write_text("not a partial")
    with pytest.raises(ValueError, match="notes.txt: not JSON"):
        hyservo.merge([tmp_path / "notes.txt"])


def test_check_and_listings_equal_the_cli():
    s = hyservo.load_scenario(CASE1)
    want = json.loads(cli("check", CASE1, "--json", "--no-identity").stdout)
    assert hyservo.check(s, identity=False) == want
    assert hyservo.controllers() == json.loads(cli("controllers", "--json").stdout)
    assert hyservo.plants() == json.loads(cli("plants", "--json").stdout)


class PythonPd(hyservo.Controller):
    """The plugin example's law (examples/custom-controller/example_pd.cpp) in Python."""
    name = "python_pd"
    internal_names = ("python_pd_error_m",)

    def __init__(self, theta2, kp, kd):
        self.theta2, self.kp, self.kd = theta2, kp, kd
        self.error = 0.0

    def reset(self):
        self.error = 0.0

    def step(self, y, ref):
        self.error = ref.x_m - y.x1_m
        return self.theta2 * ref.v_m_per_s + self.kp * self.error + self.kd * (
            ref.v_m_per_s - y.x2_m_per_s)

    def internals(self):
        return (self.error,)


def test_a_python_controller_equals_the_same_law_in_cpp():
    hyservo.load_plugin(PLUGIN)
    s = hyservo.load_scenario(os.path.join(SRC, "examples", "custom-controller", "example.toml"),
                              {"simulation.horizon_s": 2})
    cpp = hyservo.simulate(s, "example_pd")
    py = hyservo.simulate(s, PythonPd(s.theta_nominal[1], s["controllers.example_pd.kp"],
                                      s["controllers.example_pd.kd"]))
    assert py.controller == "python_pd" and py.completed
    for sig in ("u_cmd_V", "z1_m", "x1_m"):
        scale = np.max(np.abs(cpp[sig]))
        assert np.max(np.abs(py[sig] - cpp[sig])) <= 1e-12 * scale, sig
    assert np.max(np.abs(py["python_pd_error_m"] - cpp["example_pd_error_m"])) <= 1e-15


def test_python_controller_errors_are_raised():
    s = hyservo.load_scenario(CASE1, {"simulation.horizon_s": 0.1})

    class Raises(hyservo.Controller):
        def step(self, y, ref):
            if y.x1_m != 0.0 or ref.x_m > 1e-9:
                raise ZeroDivisionError("from the controller")
            return 0.0

    with pytest.raises(ZeroDivisionError, match="from the controller"):
        hyservo.simulate(s, Raises())

    class NotANumber(hyservo.Controller):
        def step(self, y, ref):
            return "one volt"

    with pytest.raises(ValueError, match="must return numbers"):
        hyservo.simulate(s, NotANumber())

    class Clash(hyservo.Controller):
        name = "srise"

    with pytest.raises(ValueError, match="registered C\\+\\+ controller"):
        hyservo.simulate(s, Clash())
    with pytest.raises(hyservo.ScenarioError, match="'sirse' is not defined in this scenario; did you mean 'srise'"):
        hyservo.simulate(s, "sirse")


def test_a_reference_and_a_force_from_numpy_arrays():
    s = hyservo.load_scenario(CASE1)
    t = np.arange(0, 20001) * 1e-3
    x = 0.02 * np.sin(np.pi * t) * (1 - np.exp(-0.01 * t * t))  # Case 1's reference
    sampled = s.with_reference(t, x)
    for name in ("srise", "pid"):
        a = hyservo.simulate(s, name, record_every=1000).metrics["max_abs_error_m"]
        b = hyservo.simulate(sampled, name, record_every=1000).metrics["max_abs_error_m"]
        assert abs(b - a) <= 1e-9 * a, name
    # A constant force from an array is the constant disturbance, bit for bit.
    constant = s.with_overrides({"disturbance": [{"type": "constant", "value_N": 500.0}]})
    forced = s.with_force(t, np.full(t.size, 500.0))
    assert (hyservo.simulate(forced, "pid", record_every=1000).metrics ==
            hyservo.simulate(constant, "pid", record_every=1000).metrics)
    with pytest.raises(ValueError, match="uniformly spaced"):
        s.with_reference(np.array([0.0, 0.1, 0.3]), np.zeros(3))
    with pytest.raises(ValueError, match="3 values for 4 times"):
        s.with_force(np.arange(4) * 0.1, np.zeros(3))
    with pytest.raises(hyservo.ScenarioError, match="before simulation.horizon_s"):
        s.with_reference(t[:100], x[:100])


def test_frequency_response_of_a_python_controller_equals_the_same_law_in_cpp():
    """The loop of a Python controller is measured as a C++ one's, and the plugin's law (written
    as a law) has the closed form the measurement agrees with."""
    hyservo.load_plugin(PLUGIN)
    s = hyservo.load_scenario(os.path.join(SRC, "examples", "custom-controller", "example.toml"))
    opts = dict(per_decade=2, to_Hz=100.0, settle_s=1.0)
    cpp = hyservo.frequency_response(s, "example_pd", **opts)
    py = hyservo.frequency_response(s, PythonPd(s.theta_nominal[1], s["controllers.example_pd.kp"],
                                                s["controllers.example_pd.kd"]), **opts)
    assert cpp.completed and py.completed
    assert py.controller == "python_pd" and py.model_margins is None
    assert "offers no linearisation" in py.summary["model_missing"]
    np.testing.assert_allclose(py.f_Hz, cpp.f_Hz, rtol=0)
    np.testing.assert_allclose(py.L, cpp.L, rtol=1e-9)
    np.testing.assert_allclose(cpp.L, cpp.L_model, rtol=1e-4)
    assert abs(py.margins["phase_margin_deg"] - cpp.model_margins["phase_margin_deg"]) < 0.01
    assert np.all(np.isnan(py.L_model))
    with pytest.raises(ValueError, match="to_Hz = 5000"):
        hyservo.frequency_response(s, "example_pd", to_Hz=5000.0)


def test_the_cli_input_limits_apply_in_python(tmp_path):
    """A device, a folder, a non-UTF-8 file and an oversized grid are refused with one line, as
    the CLI refuses them (they were read until MemoryError, or run)."""
    with pytest.raises(hyservo.ScenarioError, match="/dev/zero: larger than 16 MiB"):
        hyservo.load_scenario("/dev/zero")
    with pytest.raises(hyservo.ScenarioError, match="is a folder, not a scenario file"):
        hyservo.load_scenario(str(tmp_path))
    latin = tmp_path / "latin.toml"
    latin.write_bytes(b'name = "caf\xe9"\n')
    with pytest.raises(hyservo.ScenarioError, match="latin.toml: not UTF-8 text"):
        hyservo.load_scenario(latin)
    with pytest.raises(FileNotFoundError):
        hyservo.load_scenario(tmp_path / "none.toml")
    with pytest.raises(ValueError, match="/dev/zero: not JSON"):
        hyservo.merge(["/dev/zero"])
    with pytest.raises(TypeError, match="partial 1 is a int"):
        hyservo.merge([5])
    s = hyservo.default_scenario()
    with pytest.raises(ValueError, match="more than 1000000 combinations"):
        hyservo.batch(s, {"plant.mass_kg": "1:2:2000", "plant.area_m2": "1e-4:1e-3:2000"})


def test_wrong_argument_types_raise_type_errors_naming_them():
    with pytest.raises(TypeError, match="simulate: expected a hyservo.Scenario .* not a str"):
        hyservo.simulate(CASE1, "srise")
    with pytest.raises(TypeError, match="check: expected a hyservo.Scenario"):
        hyservo.check(None)
    with pytest.raises(TypeError, match="override key 5 is a int"):
        hyservo.load_scenario(CASE1, {5: 1.0})
    s = hyservo.default_scenario()
    with pytest.raises(TypeError, match="with_overrides: overrides must be a dict"):
        s.with_overrides([("plant.mass_kg", 30)])

    class P(hyservo.Controller):
        def step(self, y, r):
            return 0.0

    for call in (lambda: hyservo.batch(s, {"plant.mass_kg": [30.0]}, controllers=[P()]),
                 lambda: hyservo.montecarlo(hyservo.load_scenario(ROBUST), samples=2,
                                            controllers=["srise", P()])):
        with pytest.raises(TypeError) as e:  # one line, not pybind11's signature and scenario
            call()
        assert "give the class P, not an instance" in str(e.value)
        assert "\n" not in str(e.value) and len(str(e.value)) < 200
    assert len(hyservo.batch(s, {"simulation.horizon_s": [0.2]}, controllers="pid")) == 1
    with pytest.raises(ValueError, match="grid key 'plant.mass_kg' has no values"):
        hyservo.batch(s, {"plant.mass_kg": []})  # it segfaulted


def test_shipped_scenarios_by_name():
    names = hyservo.shipped_scenarios()
    assert "consistent-case1" in names and "robust-case1" in names
    by_name = hyservo.load_scenario("robust-case1", {"simulation.horizon_s": 1})
    by_path = hyservo.load_scenario(os.path.join(SRC, "scenarios", "robust-case1.toml"),
                                    {"simulation.horizon_s": 1})
    assert by_name.text == by_path.text
    assert hyservo.scenario_path("robust-case1.toml") == hyservo.scenario_path("robust-case1")
    with pytest.raises(FileNotFoundError, match="no shipped scenario 'robust-case9'.*robust-case1"):
        hyservo.scenario_path("robust-case9")
    with pytest.raises(OSError):
        hyservo.load_scenario("robust-case9")


def test_plausibility_warnings_as_the_cli_prints_them(tmp_path):
    assert hyservo.load_scenario(CASE1).warnings == []
    w = hyservo.load_scenario(CASE1, {"simulation.period_s": 0.2}).warnings
    assert len(w) == 1 and w[0].startswith("simulation.period_s = 0.2 s: the Nyquist frequency")
    p = subprocess.run([BIN, "run", CASE1, "--set", "simulation.period_s=0.2", "--controller",
                        "pid", "--no-series", "--quiet", "--out", str(tmp_path / "r")],
                       capture_output=True, text=True)
    assert ("warning: " + w[0]) in p.stderr


def test_the_namespace_is_the_public_api():
    names = dir(hyservo)
    for private in ("np", "os", "json", "math", "tomllib", "_hyservo", "_toml_value"):
        assert private not in names, private
    assert "merge" in names and "cluster" in names
    for public in hyservo.__all__:
        assert public in names and hasattr(hyservo, public), public
