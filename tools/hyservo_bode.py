#!/usr/bin/env python3
"""The Bode figures of a `hyservo freqresp` folder, drawn from freqresp.json and freqresp.csv
(nothing is recomputed): the loop L measured (markers) beside its closed form (line), the
sensitivities S and T, and the plant P. PNG, SVG and PDF in DIR/figures/.
"""

import csv
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hyservo_figures import FIG_WIDTH_IN, finish_axes, legend_row_figure, plt, save  # noqa: E402
from hyservo_results import die, learn_schema, ordered, read_json, style  # noqa: E402


def _float(x):
    return float(x) if x not in ("", None) else math.nan


def load_freqresp(folder):
    path = os.path.join(folder, "freqresp.json")
    if not os.path.isfile(path):
        die("%s: no freqresp.json (not a hyservo freqresp folder)" % folder, 2)
    doc = read_json(path)
    learn_schema(doc)
    rows = {}
    with open(os.path.join(folder, "freqresp.csv"), newline="") as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["controller"], []).append({k: (_float(v) if k != "controller" else v)
                                                         for k, v in r.items()})
    return doc, rows


def db(x):
    return 20.0 * math.log10(x) if x > 0 else math.nan


def unwrap(deg):
    out = []
    for d in deg:
        if out and not math.isnan(d):
            d += 360.0 * round((out[-1] - d) / 360.0)
        out.append(d)
    return out


def _margin_marks(ax_gain, ax_phase, margins, color):
    """The crossovers of L: the phase margin on the phase panel, the gain margin on the gain one."""
    if margins.get("gain_crossover_Hz"):
        ax_phase.axvline(margins["gain_crossover_Hz"], color=color, lw=0.8, alpha=0.5)
    if margins.get("phase_crossover_Hz"):
        ax_gain.axvline(margins["phase_crossover_Hz"], color=color, lw=0.8, ls=":", alpha=0.7)


def plot_bode(folder):
    doc, rows = load_freqresp(folder)
    out_dir = os.path.join(folder, "figures")
    os.makedirs(out_dir, exist_ok=True)
    amp = doc["options"]["amplitude_V"]
    title = "%s: injection %g V at the valve input" % (doc["scenario"], amp)
    names = ordered(rows.keys())

    # A legend row above the gain and phase panels (where it covers no data).
    fig = plt.figure(figsize=(FIG_WIDTH_IN, 8.6), constrained_layout=True)
    grid = fig.add_gridspec(3, 1, height_ratios=[0.3, 1.0, 1.0])
    legend_ax = fig.add_subplot(grid[0, 0])
    legend_ax.axis("off")
    ax_gain = fig.add_subplot(grid[1, 0])
    ax_phase = fig.add_subplot(grid[2, 0], sharex=ax_gain)
    for name in names:
        st, r = style(name), rows[name]
        f = [x["f_Hz"] for x in r]
        ax_gain.semilogx(f, [db(x["L_abs"]) for x in r], "o", ms=4, color=st["color"])
        ax_phase.semilogx(f, unwrap([x["L_deg"] for x in r]), "o", ms=4, color=st["color"])
        if not any(math.isnan(x["model_L_abs"]) for x in r):
            ax_gain.semilogx(f, [db(x["model_L_abs"]) for x in r], color=st["color"], ls=st["ls"],
                             marker="o", ms=0, label=st["label"])
            ax_phase.semilogx(f, unwrap([x["model_L_deg"] for x in r]), color=st["color"],
                              ls=st["ls"])
        else:
            ax_gain.plot([], [], "o", color=st["color"], label=st["label"] + " (measured only)")
        c = doc["controllers"].get(name, {})
        _margin_marks(ax_gain, ax_phase, c.get("measured") or {}, st["color"])
    ax_gain.axhline(0.0, color="k", lw=1.0)
    low, high = ax_phase.get_ylim()
    for k in range(math.ceil((low + 180.0) / 360.0), math.floor((high + 180.0) / 360.0) + 1):
        ax_phase.axhline(-180.0 + 360.0 * k, color="k", lw=0.8, alpha=0.5)
    finish_axes(ax_gain, "|L| [dB]")
    finish_axes(ax_phase, "angle L [deg]", "frequency [Hz]")
    handles, labels = ax_gain.get_legend_handles_labels()
    legend_ax.legend(handles, labels, loc="center", ncol=3)
    fig.suptitle(title + "\nL = -c/u, the loop broken at the valve input\nmarkers: measured; "
                 "lines: linearised loop; vertical lines: crossovers")
    save(fig, out_dir, "bode_loop")

    fig, axes, legend_ax = legend_row_figure(5.4, cols=2, sharey=True)
    for name in names:
        st, r = style(name), rows[name]
        f = [x["f_Hz"] for x in r]
        axes[0].semilogx(f, [db(x["S_abs"]) for x in r], marker="o", ms=3, color=st["color"],
                         ls=st["ls"], label=st["label"])
        axes[1].semilogx(f, [db(x["T_abs"]) for x in r], marker="o", ms=3, color=st["color"],
                         ls=st["ls"], label=st["label"])
    for ax in axes:
        ax.axhline(0.0, color="k", lw=1.0)
    finish_axes(axes[0], "[dB]", "frequency [Hz]")
    axes[0].set_title("|S| = |u/w|")
    finish_axes(axes[1], "", "frequency [Hz]")
    axes[1].set_title("|T| = |c/w|")
    handles, labels = axes[0].get_legend_handles_labels()
    legend_ax.legend(handles, labels, loc="center", ncol=3)
    fig.suptitle(title + ": sensitivities (measured)")
    save(fig, out_dir, "bode_sensitivity")

    fig = plt.figure(figsize=(FIG_WIDTH_IN, 5.4), constrained_layout=True)
    ax_gain, ax_phase = fig.subplots(2, 1, sharex=True)
    first = rows[names[0]]
    f = [x["f_Hz"] for x in first]
    ax_gain.semilogx(f, [db(x["P_abs_m_per_V"]) for x in first], "o-", ms=3, color="k")
    ax_phase.semilogx(f, unwrap([x["P_deg"] for x in first]), "o-", ms=3, color="k")
    finish_axes(ax_gain, "|P| [dB re 1 m/V]")
    finish_axes(ax_phase, "angle P [deg]", "frequency [Hz]")
    fig.suptitle(title + ":\nplant from valve input to position (measured in %s's loop)"
                 % style(names[0])["label"])
    save(fig, out_dir, "bode_plant")
    print("wrote Bode figures of %s to %s" % (doc["scenario"], out_dir))


def _cell(v, fmt="%.4g"):
    return fmt % v if v is not None else "none"


def frequency_section(root, image_tag, escape):
    """The report's section: every `hyservo freqresp` folder under ROOT (ROOT/*/freqresp.json),
    its margins measured and in closed form, and its loop's Bode figure."""
    folders = sorted(os.path.join(root, e) for e in os.listdir(root)
                     if os.path.isfile(os.path.join(root, e, "freqresp.json")))
    if not folders:
        return ""
    out = ("<h2 id='freqresp'>Frequency response and margins</h2><p>From <code>hyservo "
           "freqresp</code>: the loop broken at the valve input, measured on the simulation "
           "(a stepped sine) and in closed form for the loop linearised about rest "
           "(docs/analysis.md).</p>")
    for d in folders:
        doc, _ = load_freqresp(d)
        rows = ""
        for name in ordered(doc["controllers"]):
            c = doc["controllers"][name]
            for what, m in (("measured", c["measured"]), ("linear", c.get("model"))):
                if not m:
                    continue
                cells = [_cell(m["gain_margin_dB"]), _cell(m["phase_crossover_Hz"]),
                         _cell(m["phase_margin_deg"]), _cell(m["gain_crossover_Hz"]),
                         _cell(m["bandwidth_Hz"]), _cell(m["peak_sensitivity"])]
                rows += "<tr><th>%s</th><td>%s</td>%s</tr>" % (
                    escape(style(name)["label"]), what, "".join("<td>%s</td>" % x for x in cells))
        out += ("<h3>%s <span class='small'>(<code>%s</code>, injection %g V)</span></h3>"
                "<table><tr><th></th><th></th><th>GM dB</th><th>at Hz</th><th>PM deg</th>"
                "<th>at Hz</th><th>bandwidth Hz</th><th>M<sub>s</sub></th></tr>%s</table>" %
                (escape(doc["scenario"]), escape(os.path.relpath(d, root)),
                 doc["options"]["amplitude_V"], rows))
        figure = os.path.join(d, "figures", "bode_loop.png")
        if os.path.isfile(figure):
            out += image_tag(figure, "Bode plot of the loop")
    return out
