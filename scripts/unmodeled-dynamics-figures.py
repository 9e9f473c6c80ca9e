#!/usr/bin/env python3
"""Figures of docs/unmodeled-dynamics.md from the benchmark's sweeps (benchmarks/hyservo.toml).

    scripts/unmodeled-dynamics-figures.py BENCH OUT
        (reads BENCH/steps/{spool,coulomb,area-ratio}-sweep/batch.csv, BENCH: the folder
        `hyservo benchmark` wrote)

Writes OUT/spool_sweep.png, OUT/coulomb_sweep.png and OUT/area_ratio_sweep.png (and .svg, .pdf): per
controller, max |z1| and max |u_cmd| against the swept parameter, u_sat drawn, runs stopped early
marked x; and OUT/sweeps.md: per controller, the bandwidths at which the command exceeded u_sat
(or the run stopped) and the largest max |z1| and max |u_cmd| over the spool sweep.
"""
import csv
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from hyservo_figures import FIG_WIDTH_IN, finish_axes, plt, save  # noqa: E402
from hyservo_results import learn_schema, ordered, style  # noqa: E402

U_SAT = 0.8


def read(path, key):
    rows = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            x = float(r[key])
            err = float(r["max_abs_error_m"]) * 1e3 if r["max_abs_error_m"] else float("nan")
            u = float(r["max_abs_u_cmd_V"]) if r["max_abs_u_cmd_V"] else float("nan")
            rows.setdefault(r["controller"], []).append((x, err, u, r["completed"] == "true"))
    return {c: sorted(v) for c, v in rows.items()}


def figure(data, xlabel, title, path, logx):
    """max |z1| (log) over max |u_cmd| against the swept parameter, in the house style (one
    legend row above the panels, u_sat and the stopped runs in it), as PNG, SVG and PDF."""
    fig = plt.figure(figsize=(FIG_WIDTH_IN, 8.2), constrained_layout=True)
    grid = fig.add_gridspec(3, 1, height_ratios=[0.28, 1.0, 1.0])
    legend_ax = fig.add_subplot(grid[0])
    legend_ax.axis("off")
    a = fig.add_subplot(grid[1])
    b = fig.add_subplot(grid[2], sharex=a)
    for c in ordered(list(data)):
        pts, st = data[c], style(c)
        xs = [p[0] for p in pts]
        kw = dict(color=st["color"], ls=st["ls"], marker="o", markersize=3, label=st["label"])
        a.plot(xs, [p[1] for p in pts], **kw)
        b.plot(xs, [p[2] for p in pts], **kw)
        failed = [p for p in pts if not p[3]]  # stopped early: metrics up to the stop
        a.plot([p[0] for p in failed], [p[1] for p in failed], "x", color="k", markersize=8)
        b.plot([p[0] for p in failed], [p[2] for p in failed], "x", color="k", markersize=8)
    b.axhline(U_SAT, color="#444444", lw=1.4, ls="-.")
    for ax in (a, b):
        if logx:
            ax.set_xscale("log")
    a.set_yscale("log")
    finish_axes(a, "max $|z_1|$ [mm] (log)")
    finish_axes(b, "max $|u_{cmd}|$ [V]", xlabel)
    handles, labels = a.get_legend_handles_labels()
    from matplotlib.lines import Line2D
    handles += [Line2D([], [], color="k", ls="", marker="x", markersize=8),
                Line2D([], [], color="#444444", lw=1.4, ls="-.")]
    labels += ["run stopped (pressure envelope)", "$u_{sat}$ = %g V" % U_SAT]
    legend_ax.legend(handles, labels, loc="center", ncol=3, frameon=False)
    fig.suptitle(title)
    save(fig, os.path.dirname(path), os.path.splitext(os.path.basename(path))[0])


def main(bench, out):
    steps = os.path.join(bench, "steps")
    learn_schema(json.load(open(os.path.join(steps, "unmodeled-valve-case1", "summary.json"))))
    spool = read(os.path.join(steps, "spool-sweep", "batch.csv"), "plant.spool.bandwidth_hz")
    figure(spool, "spool bandwidth f_v [Hz] (log)",
           "Consistent Case 1 with a spool lag\nthe controllers do not model",
           os.path.join(out, "spool_sweep.png"), True)
    coulomb = read(os.path.join(steps, "coulomb-sweep", "batch.csv"), "plant.friction.coulomb_N")
    figure(coulomb, "Coulomb friction F_C [N]",
           "Consistent Case 1, 100 Hz spool,\nCoulomb friction (v_eps = 1 mm/s)",
           os.path.join(out, "coulomb_sweep.png"), False)
    ratio = read(os.path.join(steps, "area-ratio-sweep", "batch.csv"), "plant.rod_side_area_m2")
    ratio = {c: [(a / 9e-4, e, u, ok) for a, e, u, ok in pts] for c, pts in ratio.items()}
    figure(ratio, "area ratio alpha = A_B / A_A",
           "Single-rod cylinder with friction and end stops,\nthe controllers on the symmetric model",
           os.path.join(out, "area_ratio_sweep.png"), False)
    table = ["| controller | spool bandwidths beyond u_sat (Hz) | largest max &#124;z1&#124; mm, "
             "spool sweep | largest max &#124;u_cmd&#124; V, spool sweep |", "|---|---|---:|---:|"]
    for c in ordered(list(spool)):
        pts = spool[c]
        beyond = [f"{p[0]:g}" for p in pts if not p[3] or p[2] > U_SAT]
        table.append(f"| {style(c)['label']} | {', '.join(beyond) if beyond else 'none'} | "
                     f"{max(p[1] for p in pts):.3g} | {max(p[2] for p in pts):.3f} |")
    with open(os.path.join(out, "sweeps.md"), "w") as f:
        f.write("\n".join(table) + "\n")
    print("wrote %s/{spool,coulomb,area_ratio}_sweep.png, .svg, .pdf and sweeps.md" % out)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip())
    os.makedirs(sys.argv[2], exist_ok=True)
    main(sys.argv[1], sys.argv[2])
