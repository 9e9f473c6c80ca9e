#!/usr/bin/env python3
"""Writes quickstart.ipynb from the cells below (edit here, rerun, commit both): the notebook's
source in reviewable form. tests run the notebook itself (jupyter nbconvert --execute)."""
import os

import nbformat
from nbformat.v4 import new_code_cell, new_markdown_cell, new_notebook

cells = [
    new_markdown_cell("""# hyservo from Python: a quickstart

Load a scenario, run SRISE and RISE on it, plot them, run a Monte Carlo study, and try a
controller written in Python against the C++ ones. Every number is computed by the same C++
library as the `hyservo` command (docs/python.md). Run it with the module on the path:
`PYTHONPATH=build/release/python jupyter notebook examples/python/quickstart.ipynb`."""),
    new_code_cell("""import os
import numpy as np
import matplotlib.pyplot as plt
import hyservo

root = os.environ.get("HYSERVO_SOURCE_DIR", os.path.join("..", ".."))
print("hyservo", hyservo.__version__)"""),
    new_markdown_cell("""## A scenario and a run

`load_scenario` reads a scenario file; values are read and changed by their dotted keys, and
every change is validated as if written in the file. `simulate` returns numpy arrays."""),
    new_code_cell("""s = hyservo.load_scenario(os.path.join(root, "scenarios", "consistent-case1.toml"))
print(s)
print("mass", s["plant.mass_kg"], "kg; SRISE k1 =", s["controllers.srise.k1"])
runs = {name: hyservo.simulate(s, name) for name in ("srise", "rise")}
for name, r in runs.items():
    print(name, "max|z1| = %.3f mm" % (1e3 * r.metrics["max_abs_error_m"]),
          "max|u_cmd| = %.3f V" % r.metrics["max_abs_u_cmd_V"])"""),
    new_code_cell("""fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
for name, r in runs.items():
    ax1.plot(r.time_s, 1e3 * r["z1_m"], label=name)
    ax2.plot(r.time_s, r["u_cmd_V"], label=name)
ax1.set_ylabel("z1 [mm]"); ax2.set_ylabel("u_cmd [V]"); ax2.set_xlabel("t [s]")
ax1.legend(); fig.tight_layout()"""),
    new_markdown_cell("""## Changing a value

A bad value is refused with the key, the value and the range expected; the scenario keeps its
previous value."""),
    new_code_cell("""try:
    s["plant.mass_kg"] = -1.0
except hyservo.ScenarioError as e:
    print("refused:", e)
stiffer = s.with_overrides({"controllers.srise.k1": 100.0})
print(stiffer.overrides)
print("SRISE max|z1| with k1 = 50: %.3f mm, with k1 = 100: %.3f mm" % (
    1e3 * runs["srise"].metrics["max_abs_error_m"],
    1e3 * hyservo.simulate(stiffer, "srise").metrics["max_abs_error_m"]))"""),
    new_markdown_cell("""## A Monte Carlo study

The true plant drawn from the scenario's `[uncertainty]` box; `samples` is a table with
samples.csv's columns, `summary` the montecarlo.json."""),
    new_code_cell("""robust = hyservo.load_scenario(os.path.join(root, "scenarios", "robust-case1.toml"))
mc = hyservo.montecarlo(robust, samples=40, seed=1, controllers=["srise", "rise"])
fig, ax = plt.subplots(figsize=(7, 3))
for name in ("srise", "rise"):
    rows = [i for i, c in enumerate(mc.samples["controller"]) if c == name]
    ax.hist(1e3 * mc.samples["max_abs_error_m"][rows], bins=15, alpha=0.6, label=name)
ax.set_xlabel("max |z1| [mm] over 40 drawn plants"); ax.legend(); fig.tight_layout()
for name, c in mc.summary["controllers"].items():
    print(name, "p95 of max|z1| = %.3f mm" % (1e3 * c["metrics"]["max_abs_error_m"]["p95"]))"""),
    new_markdown_cell("""## A controller of your own, in Python

Subclass `hyservo.Controller` and define `step(y, ref)`; the C++ simulator calls it once a
period. Here a PD law with the design model's velocity feedforward, against SRISE. When it
works, write it in C++ as one file (examples/custom-controller) for a hundred times the speed."""),
    new_code_cell("""class Pd(hyservo.Controller):
    name = "my_pd"
    internal_names = ("my_pd_error_m",)

    def __init__(self, theta2, kp, kd=0.0):
        self.theta2, self.kp, self.kd, self.error = theta2, kp, kd, 0.0

    def reset(self):
        self.error = 0.0

    def step(self, y, ref):
        self.error = ref.x_m - y.x1_m
        return self.theta2 * ref.v_m_per_s + self.kp * self.error + self.kd * (ref.v_m_per_s - y.x2_m_per_s)

    def internals(self):
        return (self.error,)

mine = hyservo.simulate(s, Pd(s.theta_nominal[1], kp=157.77))
print(mine)
fig, ax = plt.subplots(figsize=(7, 3))
ax.plot(mine.time_s, 1e3 * mine["z1_m"], label="my PD (Python)")
ax.plot(runs["srise"].time_s, 1e3 * runs["srise"]["z1_m"], label="SRISE")
ax.set_xlabel("t [s]"); ax.set_ylabel("z1 [mm]"); ax.legend(); fig.tight_layout()"""),
    new_markdown_cell("""## The paper's conditions

`check` gives what `hyservo check --json` gives: the bound (13), Λ of (20) with its analytic
bounds on γ1·kr1, the β condition (17)."""),
    new_code_cell("""c = hyservo.check(s, identity=False)
print("bound (13) holds:", c["bound13"]["holds"])
print("Lambda (20) positive definite:", c["lambda_20"]["positive_definite"],
      "| no gains can make it so:", c["lambda_20_bounds"]["no_positive_definite_gains"])
print("Theorem 1's conditions hold:", c["theorem1_conditions_hold"])"""),
]

nb = new_notebook(cells=cells, metadata={
    "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
    "language_info": {"name": "python"}})
here = os.path.dirname(os.path.abspath(__file__))
nbformat.write(nb, os.path.join(here, "quickstart.ipynb"))
print("wrote quickstart.ipynb")
