#!/usr/bin/env python3
"""The figure of the saturation sweep (docs/saturation.md): for each saturation scenario, against
the initial position error, each controller's demand over u_sat (its largest command with the
limit lifted, over u_sat), the share of periods at the limit, the recovery time (the last period
with |z1| beyond [metrics] error_band_m) and the control effort (total variation of u_cmd), as
shipped. Reads the benchmark's steps (benchmarks/hyservo.toml): the sweep as shipped and with
the limit lifted, and the scenario's own run for u_sat. Writes OUT/sweep.{png,svg,pdf} and
OUT/sweep.md (the table behind it).

    saturation-figures.py BENCH OUT   (BENCH: the folder `hyservo benchmark` wrote)
"""
import csv
import json
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tools"))
from hyservo_figures import FIG_DPI, FIG_WIDTH_IN, finish_axes, plt  # noqa: E402
from hyservo_results import learn_schema, style  # noqa: E402

# scenario: (the step of its sweep as shipped, the step of the same sweep with u_sat lifted)
SCENARIOS = {"saturation-initial-error": ("saturation-sweep", "saturation-demand"),
             "saturation-low-usat": ("saturation-low-usat-sweep", "saturation-low-usat-demand")}


def rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def number(r, key, scale=1.0):
    v = r.get(key, "")
    return float(v) * scale if v not in ("", None) else float("nan")


def main(bench, out):
    steps = os.path.join(bench, "steps")
    for s in SCENARIOS:
        learn_schema(json.load(open(os.path.join(steps, s, "summary.json"))))
    fig, axes = plt.subplots(4, len(SCENARIOS), figsize=(FIG_WIDTH_IN, 11.0), sharex="col",
                             constrained_layout=True, squeeze=False)
    table = ["| scenario | initial error mm | controller | demand / u_sat | share at the limit | "
             "recovery ms | TV(u_cmd) V/s | rms z1 mm |", "|---|---|---|---|---|---|---|---|"]
    for col, s in enumerate(SCENARIOS):
        u_sat = json.load(open(os.path.join(steps, s, "summary.json")))["simulation"]["u_sat_V"]
        sweep_step, demand_step = SCENARIOS[s]
        sweep = rows(os.path.join(steps, sweep_step, "batch.csv"))
        demand = rows(os.path.join(steps, demand_step, "batch.csv"))
        key = "simulation.initial.position_m"
        names = []
        for r in sweep:
            if r["controller"] not in names:
                names.append(r["controller"])
        for name in names:
            st = style(name)
            sw = [r for r in sweep if r["controller"] == name]
            de = {r[key]: r for r in demand if r["controller"] == name}
            x = [number(r, key, 1e3) for r in sw]
            ratio = [number(de[r[key]], "max_abs_u_cmd_V") / u_sat for r in sw]
            share = [number(r, "saturated_fraction") for r in sw]
            recovery = [number(r, "last_outside_band_s", 1e3) for r in sw]
            effort = [number(r, "u_cmd_variation_V_per_s") for r in sw]
            kw = dict(color=st["color"], ls=st["ls"], marker="o", markersize=3, label=st["label"])
            for ax, y in zip(axes[:, col], (ratio, share, recovery, effort)):
                ax.plot(x, y, **kw)
            for r, q in zip(sw, ratio):
                table.append("| %s | %.0f | %s | %.3g | %.2g | %.3g | %.3g | %.3g |" % (
                    s, number(r, key, 1e3), st["label"], q, number(r, "saturated_fraction"),
                    number(r, "last_outside_band_s", 1e3), number(r, "u_cmd_variation_V_per_s"),
                    number(r, "rms_error_m", 1e3)))
        axes[0, col].axhline(1.0, color="#444444", lw=1.0, ls="-.")
        axes[0, col].set_yscale("log")
        axes[0, col].set_title("%s\n(u_sat = %g V)" % (s, u_sat))
        finish_axes(axes[0, col], "demand / u_sat" if col == 0 else "")
        finish_axes(axes[1, col], "share at the limit" if col == 0 else "")
        finish_axes(axes[2, col], "recovery [ms]" if col == 0 else "")
        finish_axes(axes[3, col], "TV(u_cmd) [V/s]" if col == 0 else "", "initial error [mm]")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=6, bbox_to_anchor=(0.5, 1.0))
    for ext in ("png", "svg", "pdf"):
        fig.savefig(os.path.join(out, "sweep." + ext), dpi=FIG_DPI, bbox_inches="tight")
    plt.close(fig)
    with open(os.path.join(out, "sweep.md"), "w") as f:
        f.write("\n".join(table) + "\n")
    print("wrote %s/sweep.png, .svg, .pdf and sweep.md" % out)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip())
    os.makedirs(sys.argv[2], exist_ok=True)
    sys.exit(main(sys.argv[1], sys.argv[2]))
