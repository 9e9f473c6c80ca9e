#!/usr/bin/env python3
"""The exported FMUs run by fmusim (the Modelica Association's FMU simulator, which validates
modelDescription.xml against the FMI 2.0 schema first), against hyservo runs of the same
scenario: a controller FMU driven by a run's measurements gives the run's u_cmd_V one
communication point later (docs/fmu.md), the plant FMU driven by its u_V gives its x1_m; bad
parameters, inputs and step sizes get fmi2Error with a message, never a crash; two instances in
one process share nothing (ctypes on the FMU's binary).

    test_fmu.py HYSERVO_BIN SOURCE_DIR WORK_DIR      (exit 77: skipped, ../shared not there)
"""
import csv
import ctypes
import math
import os
import subprocess
import sys
import zipfile

import numpy as np

BIN, SRC, WORK = sys.argv[1:4]
BUILD_SH = os.path.join(SRC, "..", "shared", "tools", "fmusim", "build.sh")
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL:", what)


def run(*args, ok=True):
    p = subprocess.run(list(args), capture_output=True, text=True)
    if ok and p.returncode != 0:
        sys.exit("command failed: %s\n%s%s" % (" ".join(args), p.stdout, p.stderr))
    return p


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def column(rs, name):
    return np.array([float(r[name]) for r in rs])


def write_csv(path, names, columns):
    with open(path, "w") as f:
        f.write(",".join(["time"] + names) + "\n")
        for i in range(len(columns[0])):
            f.write(",".join(repr(float(c[i])) for c in columns) + "\n")


def relative(a, b):
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def main():
    if not os.path.exists(BUILD_SH):
        print("SKIP: %s is not there (fmusim, the FMU validator, lives beside the project in "
              "../shared/tools/fmusim)" % os.path.normpath(BUILD_SH))
        return 77
    os.makedirs(WORK, exist_ok=True)
    fmusim = run("bash", BUILD_SH, os.path.join(WORK, "fmusim-build")).stdout.strip().splitlines()[-1]
    # The consistent Case 1 with its disturbance window moved from 10-12 s to 1-3 s, and 3 s
    # long (fmusim's input interpolation searches the input from its start at every step).
    with open(os.path.join(SRC, "scenarios", "consistent-case1.toml")) as f:
        text = f.read()
    text = text.replace("start_s = 10.0", "start_s = 1.0").replace("end_s = 12.0", "end_s = 3.0")
    check("start_s = 1.0" in text and "end_s = 3.0" in text, "the window was moved")
    scenario = os.path.join(WORK, "case1-early-window.toml")
    with open(scenario, "w") as f:
        f.write(text)
    horizon = "3"
    out = os.path.join(WORK, "run")
    run(BIN, "run", scenario, "--controller", "srise,rise_aw", "--set",
        "simulation.horizon_s=" + horizon, "--quiet", "--force", "--out", out)
    fmus = os.path.join(WORK, "fmus")
    for extra in (["--controller", "srise"], ["--controller", "rise_aw"], ["--plant"]):
        run(BIN, "export-fmu", scenario, *extra, "--out", fmus)
    run(BIN, "export-fmu", scenario, "--controller", "srise", "--reference-inputs", "--out",
        os.path.join(WORK, "fmus-ref"))

    def sim(fmu, inputs, result, *extra, ok=True):
        return run(fmusim, "--interface-type", "cs", "--stop-time", horizon, "--output-interval",
                   "2e-4", "--input-file", inputs, "--output-file", result, *extra, fmu, ok=ok)

    # Controllers: the inputs at t_k are the run's measurement at t_k (u_applied_V: the input
    # applied over the period before); the output after the step from t_k is u_cmd(t_k).
    for name in ("srise", "rise_aw"):
        r = rows(os.path.join(out, name + ".csv"))
        t, u = column(r, "time_s"), column(r, "u_V")
        u_before = np.concatenate(([0.0], u[:-1]))
        meas = [column(r, c) for c in ("x1_m", "x2_m_per_s", "x3_m_per_s2", "pL_Pa")]
        inputs = os.path.join(WORK, name + "-in.csv")
        write_csv(inputs, ["x1_m", "x2_m_per_s", "x3_m_per_s2", "pL_Pa", "u_applied_V"],
                  [t] + meas + [u_before])
        result = os.path.join(WORK, name + "-out.csv")
        sim(os.path.join(fmus, "hyservo_%s.fmu" % name), inputs, result)
        got = column(rows(result), "u_cmd_V")
        want = column(r, "u_cmd_V")
        err = relative(got[1:], want[:-1])
        print("%s FMU: u_cmd_V against the run, max relative difference %.3g" % (name, err))
        check(err <= 1e-12, "%s FMU u_cmd_V differs from the run by %.3g" % (name, err))
    # The same controller with the reference as inputs: the sine ramp's derivatives, computed here.
    r = rows(os.path.join(out, "srise.csv"))
    t = column(r, "time_s")
    a, w, c = 0.020, math.pi, 0.01
    g = 1 - np.exp(-c * t * t)
    g1 = 2 * c * t * np.exp(-c * t * t)
    g2 = (2 * c - 4 * c * c * t * t) * np.exp(-c * t * t)
    g3 = (-12 * c * c * t + 8 * c ** 3 * t ** 3) * np.exp(-c * t * t)
    s_, c_ = np.sin(w * t), np.cos(w * t)
    x = a * s_ * g
    v = a * (w * c_ * g + s_ * g1)
    acc = a * (-w * w * s_ * g + 2 * w * c_ * g1 + s_ * g2)
    jerk = a * (-w ** 3 * c_ * g - 3 * w * w * s_ * g1 + 3 * w * c_ * g2 + s_ * g3)
    u = column(r, "u_V")
    inputs = os.path.join(WORK, "ref-in.csv")
    write_csv(inputs, ["x1_m", "x2_m_per_s", "x3_m_per_s2", "pL_Pa", "u_applied_V", "x1d_m",
                       "x1d_m_per_s", "x1d_m_per_s2", "x1d_m_per_s3"],
              [t] + [column(r, n) for n in ("x1_m", "x2_m_per_s", "x3_m_per_s2", "pL_Pa")] +
              [np.concatenate(([0.0], u[:-1])), x, v, acc, jerk])
    result = os.path.join(WORK, "ref-out.csv")
    sim(os.path.join(WORK, "fmus-ref", "hyservo_srise.fmu"), inputs, result)
    err = relative(column(rows(result), "u_cmd_V")[1:], column(r, "u_cmd_V")[:-1])
    print("srise FMU, reference as inputs: max relative difference %.3g (the reference "
          "recomputed in numpy)" % err)
    check(err <= 1e-9, "srise FMU with reference inputs differs by %.3g" % err)

    # The plant: driven by the run's u_V, the scenario's force inside; then with the run's f_N
    # as a held input instead.
    inputs = os.path.join(WORK, "plant-in.csv")
    write_csv(inputs, ["u_V", "f_N"], [t, u, np.zeros_like(u)])
    result = os.path.join(WORK, "plant-out.csv")
    sim(os.path.join(fmus, "hyservo_plant.fmu"), inputs, result)
    err = relative(column(rows(result), "x1_m"), column(r, "x1_m"))
    print("plant FMU (scenario force inside): x1_m against the run, %.3g" % err)
    check(err <= 1e-12, "plant FMU x1_m differs from the run by %.3g" % err)
    write_csv(inputs, ["u_V", "f_N"], [t, u, column(r, "f_N")])
    sim(os.path.join(fmus, "hyservo_plant.fmu"), inputs, result, "--start-value",
        "scenario_force", "false")
    got, want = column(rows(result), "x1_m"), column(r, "x1_m")
    err = float(np.max(np.abs(got - want)))
    print("plant FMU (the run's f_N held over each period instead of the force at the RK4 "
          "stages): x1_m within %.3g m of the run (max |x1| %.3g m)" % (err, np.max(np.abs(want))))
    # Holding f(t_k) over the period delays the 1000 N sine by T_s/2 on average: micrometres.
    check(0 < err <= 5e-6, "plant FMU with a held force differs from the run by %.3g m" % err)

    # Bad calls: fmi2Error with a message, no crash.
    srise = os.path.join(fmus, "hyservo_srise.fmu")
    p = sim(srise, os.path.join(WORK, "srise-in.csv"), result, "--start-value", "k1", "-1", ok=False)
    check(p.returncode not in (0,) and p.returncode > 0 and "k1 = -1" in p.stdout + p.stderr,
          "a gain out of range: exit %d, %s" % (p.returncode, (p.stdout + p.stderr)[-300:]))
    p = run(fmusim, "--interface-type", "cs", "--stop-time", "0.01", "--output-interval", "1e-4",
            srise, ok=False)
    check(p.returncode > 0 and "communication step" in p.stdout + p.stderr,
          "a wrong step size: exit %d, %s" % (p.returncode, (p.stdout + p.stderr)[-300:]))
    bad = os.path.join(WORK, "nan-in.csv")
    write_csv(bad, ["x1_m"], [np.array([0.0, 2e-4, 4e-4]), np.array([0.0, float("nan"), 0.0])])
    p = run(fmusim, "--interface-type", "cs", "--stop-time", "4e-4", "--output-interval", "2e-4",
            "--input-file", bad, srise, ok=False)
    check(p.returncode > 0 and "not finite" in p.stdout + p.stderr,
          "a NaN input: exit %d, %s" % (p.returncode, (p.stdout + p.stderr)[-300:]))
    two_instances(srise)
    print("FMU tests: %d failure(s)" % len(failures))
    return 1 if failures else 0


def two_instances(fmu):
    """Two instances of one FMU in this process: stepped on different inputs, each gives what a
    lone instance gives."""
    unzipped = os.path.join(WORK, "unzipped")
    zipfile.ZipFile(fmu).extractall(unzipped)
    lib = ctypes.CDLL(os.path.join(unzipped, "binaries", "linux64", "hyservo_srise.so"))
    logger_t = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int,
                                ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p)
    messages = []
    logger = logger_t(lambda env, name, status, cat, fmt, msg: messages.append(msg))

    class Callbacks(ctypes.Structure):
        _fields_ = [("logger", logger_t), ("allocate", ctypes.c_void_p),
                    ("free", ctypes.c_void_p), ("finished", ctypes.c_void_p),
                    ("env", ctypes.c_void_p)]

    cb = Callbacks(logger, None, None, None, None)
    guid = open(os.path.join(unzipped, "modelDescription.xml")).read().split('guid="')[1].split('"')[0]
    uri = ("file://" + os.path.join(unzipped, "resources")).encode()
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                    ctypes.c_char_p, ctypes.POINTER(Callbacks), ctypes.c_int,
                                    ctypes.c_int]
    for f in ("fmi2SetupExperiment", "fmi2EnterInitializationMode", "fmi2ExitInitializationMode",
              "fmi2DoStep", "fmi2SetReal", "fmi2GetReal", "fmi2FreeInstance"):
        getattr(lib, f).restype = ctypes.c_int
    lib.fmi2SetupExperiment.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_double,
                                        ctypes.c_double, ctypes.c_int, ctypes.c_double]
    lib.fmi2DoStep.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double, ctypes.c_int]
    lib.fmi2EnterInitializationMode.argtypes = [ctypes.c_void_p]
    lib.fmi2ExitInitializationMode.argtypes = [ctypes.c_void_p]
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    vr_x1, vr_u = None, None
    for i, v in enumerate(open(os.path.join(unzipped, "modelDescription.xml")).read()
                          .split("<ScalarVariable")[1:]):
        name = v.split('name="')[1].split('"')[0]
        if name == "x1_m":
            vr_x1 = i
        if name == "u_cmd_V":
            vr_u = i

    def make(name):
        c = lib.fmi2Instantiate(name, 1, guid.encode(), uri, ctypes.byref(cb), 0, 0)
        check(c is not None, "fmi2Instantiate failed: %s" % messages)
        lib.fmi2SetupExperiment(ctypes.c_void_p(c), 0, 0.0, 0.0, 0, 0.0)
        lib.fmi2EnterInitializationMode(ctypes.c_void_p(c))
        check(lib.fmi2ExitInitializationMode(ctypes.c_void_p(c)) == 0, "init: %s" % messages)
        return ctypes.c_void_p(c)

    def step(c, k, x1):
        vr = (ctypes.c_uint * 1)(vr_x1)
        lib.fmi2SetReal(c, vr, 1, (ctypes.c_double * 1)(x1))
        check(lib.fmi2DoStep(c, k * 2e-4, 2e-4, 1) == 0, "fmi2DoStep: %s" % messages)
        out = (ctypes.c_double * 1)()
        lib.fmi2GetReal(c, (ctypes.c_uint * 1)(vr_u), 1, out)
        return out[0]

    raw = ctypes.c_void_p(lib.fmi2Instantiate(b"raw", 1, guid.encode(), uri, ctypes.byref(cb),
                                              0, 0))
    check(lib.fmi2DoStep(raw, 0.0, 2e-4, 1) == 3 and b"not initialized" in messages[-1],
          "a step before initialization is refused with a message")
    lib.fmi2FreeInstance(raw)
    check(lib.fmi2Instantiate(b"x", 1, b"{not-the-guid}", uri, ctypes.byref(cb), 0, 0) is None
          and b"GUID" in messages[-1], "a wrong GUID is refused")
    a, b, alone = make(b"a"), make(b"b"), make(b"alone")
    ua = [step(a, k, 1e-4 * k) for k in range(50) if step(b, k, -1e-3) is not None]
    ul = [step(alone, k, 1e-4 * k) for k in range(50)]
    check(ua == ul, "two instances share state: %r vs %r" % (ua[:3], ul[:3]))
    # A master's rounding drift (here 0.5 % of T_s) is accepted; a point a third of a period off,
    # or a whole one (a skipped step), is refused.
    drift = make(b"drift")
    for k in range(3):
        check(lib.fmi2DoStep(drift, k * 2e-4 + 1e-6, 2e-4, 1) == 0,
              "a communication point 0.5 %% of T_s off is accepted: %s" % messages[-1:])
    check(lib.fmi2DoStep(drift, 3 * 2e-4 + 0.7e-4, 2e-4, 1) == 3,
          "a communication point a third of a period off is refused")
    lib.fmi2FreeInstance(drift)
    check(lib.fmi2DoStep(a, 0.5, 2e-4, 1) == 3 and any(b"expected" in m for m in messages),
          "a step at the wrong time is refused with a message")
    for c in (a, b, alone):
        lib.fmi2FreeInstance(c)
    # A stop time is honoured: steps up to it are taken, one past it is refused, and a stop time
    # before the start is refused at fmi2SetupExperiment (FMI 2.0, 4.2.1).
    stop = ctypes.c_void_p(lib.fmi2Instantiate(b"stop", 1, guid.encode(), uri, ctypes.byref(cb),
                                               0, 0))
    check(lib.fmi2SetupExperiment(stop, 0, 0.0, 0.0, 1, 3 * 2e-4) == 0, "a stop time is taken")
    lib.fmi2EnterInitializationMode(stop)
    lib.fmi2ExitInitializationMode(stop)
    for k in range(3):
        check(lib.fmi2DoStep(stop, k * 2e-4, 2e-4, 1) == 0, "a step before the stop time")
    check(lib.fmi2DoStep(stop, 3 * 2e-4, 2e-4, 1) == 3 and b"stop time" in messages[-1],
          "a step past the stop time is refused with a message")
    lib.fmi2FreeInstance(stop)
    early = ctypes.c_void_p(lib.fmi2Instantiate(b"early", 1, guid.encode(), uri,
                                                ctypes.byref(cb), 0, 0))
    check(lib.fmi2SetupExperiment(early, 0, 0.0, 0.0, 1, -1.0) == 3 and
          b"before startTime" in messages[-1], "a stop time before the start is refused")
    lib.fmi2FreeInstance(early)
    check(lib.fmi2Instantiate(b"uri", 1, guid.encode(), uri + b"/%zz", ctypes.byref(cb), 0, 0)
          is None and b"percent-escape '%zz'" in messages[-1],
          "a bad percent-escape in the resource URI is named: %s" % messages[-1:])
    print("two instances in one process: independent (%d steps each)" % len(ua))


if __name__ == "__main__":
    if len(sys.argv) != 4:
        sys.exit(__doc__.strip())
    sys.exit(main())
