"""Sample replay, tuning and FMU export from Python: what `hyservo run --sample`, `hyservo tune`
and `hyservo export-fmu` give, through the same library calls."""
import json
import os
import zipfile

import numpy as np
import pytest

import hyservo
from cli_env import CASE1, PLUGIN, ROBUST, SRC, cli, read_csv


def test_replay_of_a_sample_equals_the_cli_and_the_study_row(tmp_path):
    s = hyservo.load_scenario(ROBUST)
    r = hyservo.simulate(s, "srise", sample=3, seed=7)
    cli("run", ROBUST, "--controller", "srise", "--sample", "3", "--seed", "7", "--every", "1", "--out",
        str(tmp_path / "r"), "--quiet")
    csv = read_csv(tmp_path / "r" / "srise.csv")
    for sig in r.signals:
        assert np.array_equal(r[sig], csv[sig]), sig
    mc = hyservo.montecarlo(s, samples=4, seed=7, controllers=["srise"])
    assert r.metrics["max_abs_error_m"] == mc.samples["max_abs_error_m"][3]
    with pytest.raises(ValueError, match="seed needs sample"):
        hyservo.simulate(s, "srise", seed=7)
    with pytest.raises(hyservo.ScenarioError, match="uncertainty"):
        hyservo.simulate(hyservo.load_scenario(CASE1), "srise", sample=1)


def test_tune_gives_the_cli_numbers_and_a_tuned_scenario(tmp_path):
    cli("tune", CASE1, "--controller", "pid", "--max-evals", "6", "--out", str(tmp_path / "t"))
    with open(tmp_path / "t" / "tune.json") as f:
        want = json.load(f)
    got = hyservo.tune(hyservo.load_scenario(CASE1), "pid", max_evaluations=6)
    for key in ("gains", "before", "after", "constraints", "objective", "tuning_set"):
        assert got.summary[key] == want[key], key
    assert got.found_feasible and set(got.gains) == set(want["gains"])
    tuned = got.scenario
    assert tuned.name == "consistent-case1-tuned"
    for name, value in got.gains.items():  # the file writes 10 significant digits
        assert tuned["controllers.pid." + name] == pytest.approx(value, rel=1e-9)
    with open(tmp_path / "t" / "consistent-case1-tuned.toml") as f:
        cli_text = f.read()
    strip = lambda t: [ln for ln in t.splitlines() if "Tuned by" not in ln]  # noqa: E731
    assert strip(tuned.text) == strip(cli_text)
    assert "Tuned by `hyservo.tune(" in tuned.text
    with pytest.raises(ValueError, match="objective 'best': expected 'max' or 'rms'"):
        hyservo.tune(hyservo.load_scenario(CASE1), "pid", objective="best")
    with pytest.raises(ValueError, match="has no \\[uncertainty\\] table"):
        hyservo.tune(hyservo.load_scenario(CASE1), "pid", samples=2)
    with pytest.raises(hyservo.ScenarioError, match="did you mean 'pid'"):
        hyservo.tune(hyservo.load_scenario(CASE1), "pdi")
    with pytest.raises(TypeError, match="Controller declares no gains to tune"):
        hyservo.tune(hyservo.load_scenario(CASE1), hyservo.Controller)
    with pytest.raises(TypeError, match="a registered name such as 'srise' or a "
                                        "hyservo.Controller subclass with gains, not a int"):
        hyservo.tune(hyservo.load_scenario(CASE1), 3)


def test_export_fmu(tmp_path):
    s = hyservo.load_scenario(CASE1)
    path = hyservo.export_fmu(s, controller="srise", out=tmp_path / "fmu")
    assert os.path.isfile(path) and path.endswith(".fmu")
    names = zipfile.ZipFile(path).namelist()
    assert "modelDescription.xml" in names and any(n.startswith("binaries/linux64/") for n in names)
    plant = hyservo.export_fmu(s, plant=True, out=tmp_path / "fmu")
    assert plant != path and os.path.isfile(plant)
    with pytest.raises(ValueError, match="exactly one of controller=NAME and plant=True"):
        hyservo.export_fmu(s, out=tmp_path / "x")
    with pytest.raises(ValueError, match="write them into a file first"):
        hyservo.export_fmu(s.with_overrides({"plant.mass_kg": 31}), controller="pid")
    hyservo.load_plugin(PLUGIN)
    example = hyservo.load_scenario(os.path.join(SRC, "examples", "custom-controller",
                                                 "example.toml"))
    with pytest.raises(ValueError, match="example_pd comes from the plugin"):
        hyservo.export_fmu(example, controller="example_pd", out=tmp_path / "y")
    assert not (tmp_path / "y").exists()
