#!/usr/bin/env python3
"""`hyservo run --format mat|both`: the .mat files read back with scipy.io.loadmat equal the CSV
column for column, bit for bit, and their `summary` struct equals the controller's entry of
summary.json.

    test_mat.py PATH/TO/hyservo SOURCE_DIR
"""
import csv
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.io

hyservo, src = sys.argv[1], sys.argv[2]
passed = failed = 0


def check(what, ok):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print("FAIL: " + what)


def run(*args):
    p = subprocess.run([hyservo] + list(args), capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


def same(a, b):
    """Numbers equal bit for bit (NaN equal to NaN)."""
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and
                      math.isnan(b))


with tempfile.TemporaryDirectory() as tmp:
    text = open(os.path.join(src, "scenarios", "consistent-case1.toml")).read()
    text = text.replace('horizon_s = 20.0                        # "0-20 s" [s]', "horizon_s = 11.0")
    scen = os.path.join(tmp, "short.toml")
    open(scen, "w").write(text)
    out = os.path.join(tmp, "both")
    code, msg = run("run", scen, "--format", "both", "--every", "5", "--out", out, "--quiet")
    check("run --format both exit 0: " + msg, code == 0)
    summary = json.load(open(os.path.join(out, "summary.json")))
    for name, entry in summary["controllers"].items():
        path = os.path.join(out, name + ".mat")
        check(name + ".mat written", os.path.isfile(path))
        check(name + ".csv written too", os.path.isfile(os.path.join(out, name + ".csv")))
        if not os.path.isfile(path):
            continue
        m = scipy.io.loadmat(path, squeeze_me=False, struct_as_record=False)
        rows = list(csv.reader(open(os.path.join(out, name + ".csv"))))
        header, body = rows[0], rows[1:]
        for i, col in enumerate(header):
            check("%s: variable %s" % (name, col), col in m)
            if col not in m:
                continue
            v = m[col]
            check("%s.%s is N x 1 double" % (name, col),
                  v.dtype == np.float64 and v.shape == (len(body), 1))
            expected = [float(r[i]) for r in body]
            check("%s.%s equals the CSV bit for bit" % (name, col),
                  all(same(a, b) for a, b in zip(v[:, 0].tolist(), expected)))
        s = m["summary"][0, 0]
        check("%s: summary names the scenario and controller" % name,
              str(s.scenario[0]) == "short" or str(s.scenario[0]) == summary["scenario"])
        check("%s: summary.controller" % name, str(s.controller[0]) == name)
        for key in ("max_abs_error_m", "rms_error_m", "max_abs_u_cmd_V", "saturated_fraction"):
            check("%s: summary.%s = summary.json's" % (name, key),
                  float(s.__dict__[key][0, 0]) == entry[key])
        # A MATLAB logical, which scipy reads as uint8.
        check("%s: summary.completed is a logical true" % name,
              s.completed.dtype == np.uint8 and int(s.completed[0, 0]) == 1)
        check("%s: summary.failure (null) is []" % name, s.failure.size == 0)
        # summary.json's gains are as run; the .mat has them as run and as the file writes them
        # (kr1 = 20, beta = 0.05 in the file: run multiplied by volt_gain_scale).
        as_run = s.gains_as_run[0, 0]
        for g, value in entry["gains"].items():
            check("%s: summary.gains_as_run.%s" % (name, g),
                  float(as_run.__dict__[g][0, 0]) == value)
        gains = s.gains[0, 0]
        scale = float(s.volt_gain_scale[0, 0])
        check("%s: volt_gain_scale = summary.json's" % name,
              scale == summary["volt_gain_scale"])
        if name in ("srise", "rise"):
            check("%s: summary.gains.kr1 as the file writes it (20)" % name,
                  float(gains.kr1[0, 0]) == 20.0)
            check("%s: summary.gains_as_run.kr1 = 20 x the scale" % name,
                  abs(float(as_run.kr1[0, 0]) / (20.0 * scale) - 1) < 1e-15)
        check("%s: summary.plant.mass_kg" % name, float(s.plant[0, 0].mass_kg[0, 0]) == 30.0)
        check("%s: summary.nominal" % name, "flow_gain_m3_per_s_V" in s.nominal[0, 0].__dict__)
        claims = s.claims[0, 0]
        check("%s: summary.claims has the judged claims" % name,
              str(claims.claim_1[0, 0].verdict[0]) == summary["claims"][0]["verdict"])
    check("no temporary file left",
          not any(f.startswith(".") and not f.startswith(".hyservo.") for f in os.listdir(out)))

    # mat only: no CSV; the files say so in the last line.
    out2 = os.path.join(tmp, "mat")
    code, msg = run("run", scen, "--format", "mat", "--controller", "pid", "--every", "50",
                    "--out", out2)
    check("run --format mat exit 0: " + msg, code == 0)
    check("only the .mat", sorted(f for f in os.listdir(out2) if not f.startswith(".hyservo."))
          == ["pid.mat", "summary.json"])
    check("says it wrote .mat files", "1 .mat file(s)" in msg)
    # A format the tool does not know: exit 2, nothing written.
    code, msg = run("run", scen, "--format", "xlsx", "--out", os.path.join(tmp, "bad"))
    check("unknown --format exits 2: %d" % code, code == 2)
    check("unknown --format names the choices", "csv" in msg and "mat" in msg)
    check("nothing written for it", not os.path.exists(os.path.join(tmp, "bad")))
    # A rerun over .mat files is an earlier run like CSV files are.
    code, msg = run("run", scen, "--format", "mat", "--controller", "pid", "--out", out2)
    check("a folder holding .mat files is an earlier run: exit 2", code == 2)

print("%d passed, %d failed" % (passed, failed))
sys.exit(1 if failed else 0)
