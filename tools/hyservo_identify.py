#!/usr/bin/env python3
"""The figures of a `hyservo identify` folder, drawn from fit.csv and identify.json (nothing is
recomputed): the measured x1 against the identified model's (and the residual), and the
residuals' autocorrelation and cross-correlation with u against the 99 % band, as MATLAB's
`compare` and `resid` show them. PNG, SVG and PDF in DIR/figures/.
"""

import csv
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hyservo_figures import FIG_WIDTH_IN, finish_axes, plt, save  # noqa: E402
from hyservo_results import die, minmax_decimate, read_json  # noqa: E402

import numpy as np  # noqa: E402


def load_fit(folder):
    doc = read_json(os.path.join(folder, "identify.json"))
    with open(os.path.join(folder, "fit.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        die("%s: fit.csv has no rows" % folder, 2)
    cols = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    return doc, cols


def plot_identification(folder):
    doc, c = load_fit(folder)
    out_dir = os.path.join(folder, "figures")
    os.makedirs(out_dir, exist_ok=True)
    name = os.path.basename(os.path.normpath(doc["log"]))

    fig, (ax_x, ax_e) = plt.subplots(2, 1, figsize=(FIG_WIDTH_IN, 6.4), sharex=True,
                                     constrained_layout=True)
    t = c["time_s"]
    ax_x.plot(*minmax_decimate(t, c["x1_m"] * 1e3), color="#444444", label="measured")
    ax_x.plot(*minmax_decimate(t, c["x1_model_m"] * 1e3), color="#d62728", lw=1.0,
              label="model (fit %.3f %%)" % doc["nrmse_fit_percent"])
    ax_x.legend(loc="best")
    finish_axes(ax_x, "x1 [mm]")
    ax_e.plot(*minmax_decimate(t, c["residual_m"] * 1e6), color="#1f77b4", lw=0.8)
    finish_axes(ax_e, "residual [µm]", "t [s]")
    fig.suptitle("%s: measured and identified design model" % name)
    save(fig, out_dir, "identify_fit")

    fig, (ax_a, ax_c) = plt.subplots(2, 1, figsize=(FIG_WIDTH_IN, 6.4), constrained_layout=True)
    band = doc["correlation_band"]
    auto = doc["residual_autocorrelation"]
    cross = doc["residual_input_correlation"]
    lags = len(auto) - 1
    # Lag 0 of the autocorrelation is 1 by definition and is left out.
    panels = ((ax_a, auto[1:], range(1, lags + 1), "autocorrelation of e (lags 1 ... %d)" % lags),
              (ax_c, cross, range(-lags, lags + 1), "cross-correlation of e and u"))
    for ax, values, x, title in panels:
        ax.vlines(list(x), 0, values, color="#1f77b4")
        ax.axhspan(-band, band, color="#cccccc", alpha=0.5, label="99 % band")
        ax.set_title(title)
        limit = 1.2 * max(band, max(abs(v) for v in values))
        ax.set_ylim(-limit, limit)
        finish_axes(ax, "r", "lag [periods]")
    ax_a.legend(loc="upper right")
    fig.suptitle("%s: residual tests (white: %s, independent of u: %s)" % (
        name, "yes" if doc["residuals_white"] else "no",
        "yes" if doc["residuals_independent_of_u"] else "no"))
    save(fig, out_dir, "identify_residuals")
    print("wrote figures of %s to %s" % (name, out_dir))
