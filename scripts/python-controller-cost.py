#!/usr/bin/env python3
"""What a controller written in Python costs, against the same law in C++ (the plugin example's
PD, examples/custom-controller), in one run of this script (docs/python.md):
- per controller period of a single run: the example's scenario (100 001 periods) run five times
  each without series, medians;
- per run of a Monte Carlo study of 100 samples of the same scenario on one thread: the C++
  plugin, the law as a hyservo.VectorController (numpy, one call a period for the group) and as a
  hyservo.Controller (one call a period per run); each study three times, medians, ratios to
  the plugin.

    PYTHONPATH=build/release/python scripts/python-controller-cost.py build/release/tests/libexample_pd_plugin.so
"""
import os
import statistics
import sys
import time

import hyservo


def study_classes(theta2, kp, kd):
    class VectorPd(hyservo.VectorController):
        name = "vector_pd"

        def step(self, y, ref):
            return theta2 * ref.v_m_per_s + kp * (ref.x_m - y.x1_m) + kd * (
                ref.v_m_per_s - y.x2_m_per_s)

    class RunPd(hyservo.Controller):
        name = "run_pd"

        def step(self, y, ref):
            return theta2 * ref.v_m_per_s + kp * (ref.x_m - y.x1_m) + kd * (
                ref.v_m_per_s - y.x2_m_per_s)

    return VectorPd, RunPd


def study_seconds_per_run(scenario, controller, samples=100, repeats=3):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        mc = hyservo.montecarlo(scenario, samples=samples, seed=1, controllers=[controller],
                                threads=1)
        times.append((time.perf_counter() - t) / samples)
        assert all(c == 1.0 for c in mc.samples["completed"])
    return statistics.median(times)


class PythonPd(hyservo.Controller):
    name = "python_pd"

    def __init__(self, theta2, kp, kd):
        self.theta2, self.kp, self.kd = theta2, kp, kd

    def step(self, y, ref):
        return self.theta2 * ref.v_m_per_s + self.kp * (ref.x_m - y.x1_m) + self.kd * (
            ref.v_m_per_s - y.x2_m_per_s)


def median_seconds(scenario, controller, repeats=5):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        r = hyservo.simulate(scenario, controller, record_every=100000)
        times.append(time.perf_counter() - t)
        assert r.completed
    return statistics.median(times), r.metrics["periods"]


def main(plugin):
    hyservo.load_plugin(plugin)
    here = os.path.dirname(os.path.abspath(__file__))
    s = hyservo.load_scenario(os.path.join(here, "..", "examples", "custom-controller",
                                           "example.toml"))
    py = PythonPd(s.theta_nominal[1], s["controllers.example_pd.kp"],
                  s["controllers.example_pd.kd"])
    t_cpp, n = median_seconds(s, "example_pd")
    t_py, _ = median_seconds(s, py)
    print("periods per run: %d" % n)
    print("C++ PD (plugin):   %.3f s a run, %.0f ns a period (plant, RK4 and all)" %
          (t_cpp, 1e9 * t_cpp / n))
    print("Python PD:         %.3f s a run, %.0f ns a period" % (t_py, 1e9 * t_py / n))
    print("Python's cost per step: %.2f us (ratio of run times %.1f)" %
          (1e6 * (t_py - t_cpp) / n, t_py / t_cpp))
    vector_pd, run_pd = study_classes(py.theta2, py.kp, py.kd)
    t_plugin = study_seconds_per_run(s, "example_pd")
    print("Monte Carlo, 100 samples, 1 thread, per run:")
    print("  C++ PD (plugin):          %.2f ms" % (1e3 * t_plugin))
    for label, cls in (("VectorController (numpy)", vector_pd), ("Controller (per run)", run_pd)):
        t = study_seconds_per_run(s, cls)
        print("  %-25s %.2f ms (%.1f x the plugin)" % (label + ":", 1e3 * t, t / t_plugin))
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__.strip())
    sys.exit(main(sys.argv[1]))
