"""hyservo.benchmark: the suite of `hyservo benchmark` from Python, the same scorecard, with a
Python controller in every step."""
import json
import os
import subprocess

import pytest

import hyservo

SRC = os.environ["HYSERVO_SOURCE_DIR"]
SUITE = os.path.join(SRC, "tests", "data", "benchmark-short.toml")


def test_the_scorecard_is_the_commands(tmp_path):
    card = hyservo.benchmark(SUITE, out=tmp_path / "py")
    assert card["ran"] == ["case1", "tune", "robust", "masses"] and card["kept"] == []
    subprocess.run([os.environ["HYSERVO_BIN"], "benchmark", SUITE, "--out",
                    str(tmp_path / "cli"), "--quiet"], check=True, capture_output=True)
    with open(tmp_path / "cli" / "scorecard.json") as f:
        cli = json.load(f)
    assert {k: v for k, v in card.items() if k not in ("ran", "kept")} == cli
    with open(tmp_path / "py" / "scorecard.json") as f:
        assert json.load(f) == cli
    again = hyservo.benchmark(SUITE, out=tmp_path / "py")
    assert again["ran"] == [] and again["kept"] == ["case1", "tune", "robust", "masses"]


def test_a_python_controller_takes_part(tmp_path):
    class Proportional(hyservo.Controller):
        name = "proportional"

        def step(self, y, ref):
            return 400.0 * (ref.x_m - y.x1_m)

    card = hyservo.benchmark(SUITE, controllers=[Proportional], out=tmp_path / "b")
    assert card["controllers"] == ["srise", "pid", "proportional"]
    row = card["table"]["proportional"]
    assert row["case1_max_error"] > 0 and row["robust_p95"] > 0
    # It declares no gains: the tuning step records it as not tuned and goes on.
    with open(tmp_path / "b" / "steps" / "tune" / "result.json") as f:
        tuned = json.load(f)["controllers"]["proportional"]
    assert tuned["tuned"] is False and "no tunable gains" in tuned["not_tuned"]
    assert row["tuned_max_error"] is None
    assert "proportional" not in [c["name"] for c in hyservo.controllers()]


def test_bad_input_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match="srsie"):
        hyservo.benchmark(SUITE, controllers=["srsie"], out=tmp_path / "x")
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\ncontrollers = ["pid"]\n[[step]]\nname = "a"\nkidn = "run"\n')
    with pytest.raises(ValueError, match="did you mean 'kind'"):
        hyservo.benchmark(bad, out=tmp_path / "y")
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()
