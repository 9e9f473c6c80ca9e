"""hyservo.identify and hyservo.excite against `hyservo identify` and `hyservo excite`: the same
log, the same estimate. Run by ctest (python_module) beside test_hyservo.py, with its environment."""
import json
import os
import subprocess

import numpy as np
import pytest

import hyservo

BIN = os.environ["HYSERVO_BIN"]
ROBUST = os.path.join(os.environ["HYSERVO_SOURCE_DIR"], "scenarios", "robust-case1.toml")


def test_identify_gives_what_the_cli_gives(tmp_path):
    log = tmp_path / "log.csv"
    subprocess.run([BIN, "excite", ROBUST, "--respond", "--duration-s", "5", "--out", str(log)],
                   check=True, capture_output=True)
    subprocess.run([BIN, "identify", str(log), "--scenario", ROBUST, "--out", str(tmp_path / "id"),
                    "--quiet"], check=True)
    cli = json.loads((tmp_path / "id" / "identify.json").read_text())
    data = np.genfromtxt(log, delimiter=",", names=True)
    # The same log from Python: excite gives the same columns bit for bit.
    s = hyservo.load_scenario(ROBUST)
    e = hyservo.excite(s, duration_s=5, respond=True)
    assert e["failure"] == ""
    np.testing.assert_array_equal(e["u"], data["u_V"])
    np.testing.assert_array_equal(e["x1"], data["x1_m"])
    r = hyservo.identify(data["time_s"], data["u_V"], data["x1_m"], scenario=s)
    oe = cli["output_error"]
    assert list(r.theta) == [oe["theta1_V_s3_per_m"], oe["theta2_V_s_per_m"],
                             oe["theta3_V_s2_per_m"]]
    assert list(r.interval) == oe["interval_half_width"]
    assert r.fit_percent == cli["nrmse_fit_percent"]
    assert abs(r.theta[1] / 1.6189288 - 1) < 1e-4
    assert "[nominal]" in r.fragment and r.no_fragment is None
    assert r.x1_model.shape == data["x1_m"].shape and not r.x1_model.flags.writeable


def test_bad_logs_and_options_are_value_errors():
    e = hyservo.excite(duration_s=1, respond=True)
    with pytest.raises(ValueError, match="expected one length"):
        hyservo.identify(e["time"], e["u"][:10], e["x1"])
    with pytest.raises(ValueError, match="uniformly spaced"):
        hyservo.identify(e["time"] ** 2, e["u"], e["x1"])
    with pytest.raises(ValueError, match=r"confidence = 2 is out of range"):
        hyservo.identify(e["time"], e["u"], e["x1"], confidence=2)
    with pytest.raises(ValueError, match="'square': expected \"prbs\""):
        hyservo.excite(signal="square")
    with pytest.raises(ValueError, match="amplitude_V = 'big': expected a number"):
        hyservo.excite(amplitude_V="big")
