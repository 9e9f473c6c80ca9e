#!/usr/bin/env python3
"""Figures of docs/unmodeled-dynamics.md from the sweeps of scripts/unmodeled-dynamics-study.sh.

    scripts/unmodeled-dynamics-figures.py OUT     (reads OUT/{spool,coulomb,area-ratio}-sweep.csv)

Writes OUT/spool_sweep.png, OUT/coulomb_sweep.png and OUT/area_ratio_sweep.png (and .svg): per
controller, max |z1| and max |u_cmd| against the swept parameter, u_sat drawn, runs stopped early
marked x; and prints, per controller, the bandwidths at which the command exceeded u_sat and the
largest max |z1| and max |u_cmd| over the spool sweep.
"""
import csv
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABEL = {"srise": "SRISE", "rise": "RISE", "rise_aw": "RISE-AW", "pid": "PID", "arc": "ARC",
         "adrc": "ADRC"}
STYLE = {"srise": ("#0072B2", "-"), "rise": ("#D55E00", "--"), "rise_aw": ("#CC79A7", ":"),
         "pid": ("#009E73", "-."), "arc": ("#E69F00", "-"), "adrc": ("#56B4E9", "--")}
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
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4.6))
    for c, pts in data.items():
        color, style = STYLE.get(c, ("k", "-"))
        xs = [p[0] for p in pts]
        a.plot(xs, [p[1] for p in pts], style, color=color, marker="o", ms=3, label=LABEL.get(c, c))
        b.plot(xs, [p[2] for p in pts], style, color=color, marker="o", ms=3, label=LABEL.get(c, c))
        failed = [p for p in pts if not p[3]]  # stopped early: metrics up to the stop
        a.plot([p[0] for p in failed], [p[1] for p in failed], "x", color="k", ms=8)
        b.plot([p[0] for p in failed], [p[2] for p in failed], "x", color="k", ms=8)
    b.axhline(U_SAT, color="k", lw=0.8)
    b.text(b.get_xlim()[0], U_SAT, " u_sat = 0.8 V", va="bottom", fontsize=8)
    for ax in (a, b):
        if logx:
            ax.set_xscale("log")
        ax.set_xlabel(xlabel)
        ax.grid(alpha=0.3)
    a.set_yscale("log")
    a.set_ylabel("max |z1| [mm] (log); x: run stopped (envelope)")
    b.set_ylabel("max |u_cmd| [V]")
    a.legend(fontsize=8, ncol=2)
    fig.suptitle(title)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.splitext(path)[0] + "." + ext, dpi=150)
    plt.close(fig)


def main():
    out = sys.argv[1]
    spool = read(os.path.join(out, "spool-sweep.csv"), "plant.spool.bandwidth_hz")
    figure(spool, "spool bandwidth f_v [Hz] (log)",
           "Consistent Case 1: the true valve has a spool lag the controllers do not model",
           os.path.join(out, "spool_sweep.png"), True)
    coulomb = read(os.path.join(out, "coulomb-sweep.csv"), "plant.friction.coulomb_N")
    figure(coulomb, "Coulomb friction F_C [N]",
           "Consistent Case 1, 100 Hz spool, Coulomb friction (v_eps = 1 mm/s)",
           os.path.join(out, "coulomb_sweep.png"), False)
    ratio = read(os.path.join(out, "area-ratio-sweep.csv"), "plant.rod_side_area_m2")
    ratio = {c: [(a / 9e-4, e, u, ok) for a, e, u, ok in pts] for c, pts in ratio.items()}
    figure(ratio, "area ratio alpha = A_B / A_A",
           "Single-rod cylinder with friction and end stops, controllers on the symmetric model",
           os.path.join(out, "area_ratio_sweep.png"), False)
    print("per controller: the swept bandwidths [Hz] at which |u_cmd| exceeded u_sat, and the largest "
          "max|z1| [mm] and max|u_cmd| [V] over the sweep")
    for c, pts in spool.items():
        beyond = [f"{p[0]:g}" for p in pts if not p[3] or p[2] > U_SAT]
        print(f"  {LABEL.get(c, c)}: beyond u_sat at {', '.join(beyond) if beyond else 'none'};"
              f" max|z1| {max(p[1] for p in pts):.3g} mm, max|u_cmd| {max(p[2] for p in pts):.3f} V")

if __name__ == "__main__":
    main()
