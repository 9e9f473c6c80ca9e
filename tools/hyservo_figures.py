#!/usr/bin/env python3
"""The figures of hyservo runs and Monte Carlo studies, drawn from the files the simulator wrote
(nothing is recomputed: every curve is a column of a CSV file). Each figure is written as PNG,
SVG and PDF. Long series are decimated for drawing by keeping the minimum and the maximum of each
bin, so every spike stays visible. Needs matplotlib (Debian: python3-matplotlib).
"""

import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hyservo_results import (column, die, load_run, load_study, minmax_decimate,  # noqa: E402
                             ordered, style, write_atomically)

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    import numpy as np
except ImportError as e:  # the CLI checks first; this is for direct use
    die("matplotlib is missing (%s): install it with 'apt-get install python3-matplotlib'" % e)



# Drawn at a page's full width (7 in) with 14 pt text, so that scaled into a 3.5 in column the
# text is still 7 pt (6.5 pt for ticks and legends); PNG at 200 dpi, SVG and PDF beside it.
FIG_WIDTH_IN = 7.0
FIG_DPI = 200
plt.rcParams.update({"font.size": 14, "axes.titlesize": 14, "axes.labelsize": 14,
                     "legend.fontsize": 13, "xtick.labelsize": 13, "ytick.labelsize": 13,
                     "figure.titlesize": 14, "lines.linewidth": 1.6, "legend.frameon": False})


def save(fig, out_dir, stem, **options):
    """The figure as PNG, SVG and PDF, each file written whole or not at all."""
    for ext in ("png", "svg", "pdf"):
        write_atomically(os.path.join(out_dir, stem + "." + ext),
                         lambda tmp, ext=ext: fig.savefig(tmp, format=ext, dpi=FIG_DPI, **options))
    plt.close(fig)


def legend_row_figure(height, cols=1, sharey=False):
    """A figure of `cols` panels side by side under a thin row that holds their legend (where
    it covers no data): (fig, axes, legend_ax)."""
    fig = plt.figure(figsize=(FIG_WIDTH_IN, height), constrained_layout=True)
    grid = fig.add_gridspec(2, cols, height_ratios=[0.3, 1.0])
    legend_ax = fig.add_subplot(grid[0, :])
    legend_ax.axis("off")
    axes = [fig.add_subplot(grid[1, 0])]
    for c in range(1, cols):
        axes.append(fig.add_subplot(grid[1, c], sharey=axes[0] if sharey else None))
    return fig, axes, legend_ax


def finish_axes(ax, ylabel, xlabel=None):
    ax.set_ylabel(ylabel)
    if xlabel:
        ax.set_xlabel(xlabel)
    ax.grid(True, alpha=0.3)


def panel_grid(n, top_panel=False):
    """One panel per controller, in one column up to three and in two beyond (the figure stays
    at most ~9 in tall); with top_panel, one more panel across the top. In two columns a thin
    row above the panels holds their one legend (returned as legend_ax, else None)."""
    cols = 1 if n <= 3 else 2
    rows = (n + cols - 1) // cols
    ratios = ([1.1] if top_panel else []) + ([0.12] if cols == 2 else []) + [1.0] * rows
    height = (3.2 if cols == 1 else 2.8) * rows + (3.4 if top_panel else 0.0) + \
        (0.45 if cols == 2 else 0.0)
    fig = plt.figure(figsize=(FIG_WIDTH_IN, height), constrained_layout=True)
    grid = fig.add_gridspec(len(ratios), cols, height_ratios=ratios)
    axes = [fig.add_subplot(grid[0, :])] if top_panel else []
    legend_ax = None
    if cols == 2:
        legend_ax = fig.add_subplot(grid[len(axes), :])
        legend_ax.axis("off")
    first = len(ratios) - rows
    for i in range(n):
        r, c = divmod(i, cols)
        ax = fig.add_subplot(grid[first + r, c])
        if r == rows - 1 or i + cols >= n:
            ax.set_xlabel("time [s]")
        axes.append(ax)
    return fig, axes, legend_ax


def plot_run(run_dir):
    summary, series, _ = load_run(run_dir)
    if not series:
        die("%s: no CSV files to plot" % run_dir, 2)
    out_dir = os.path.join(run_dir, "figures")
    os.makedirs(out_dir, exist_ok=True)
    title = summary.get("scenario", os.path.basename(run_dir))
    usat = summary["simulation"]["u_sat_V"]
    window = summary.get("disturbance_window_s")
    names = ordered(series)
    any_run = series[names[0]]
    t_all = any_run["time_s"]

    # Fig. 3 / Fig. 7: desired trajectory (and the positions reached).
    fig, ax = plt.subplots(figsize=(FIG_WIDTH_IN, 4.6), constrained_layout=True)
    t, y = minmax_decimate(t_all, any_run["x1d_m"] * 1e3)
    ax.plot(t, y, color="black", lw=2.0, label="desired $x_{1d}$")
    for name in names:
        s = series[name]
        t, y = minmax_decimate(s["time_s"], s["x1_m"] * 1e3)
        ax.plot(t, y, color=style(name)["color"], lw=1.0, ls=style(name)["ls"],
                label="$x_1$, " + style(name)["label"])
    finish_axes(ax, "position [mm]", "time [s]")
    ax.set_title(title + ": desired trajectory and positions reached")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.22), ncol=3)  # below: covers nothing
    save(fig, out_dir, "trajectory")

    # Fig. 4: disturbance.
    fig, ax = plt.subplots(figsize=(FIG_WIDTH_IN, 3.2), constrained_layout=True)
    t, y = minmax_decimate(t_all, any_run["f_N"])
    ax.plot(t, y, color="black", lw=1.5)
    finish_axes(ax, "force f [N]", "time [s]")
    ax.set_title(title + ": disturbance f(t)")
    save(fig, out_dir, "disturbance")

    # Fig. 5 / Fig. 8: control input, one panel per controller: the applied u as a grey band under
    # the command in the controller's colour (both visible where they differ), the limits marked,
    # and the y-axis fitted to the signal (when it stays under u_sat / 2 the panel gives its peak
    # over u_sat instead of the limit lines).
    def input_legend_handles():
        from matplotlib.lines import Line2D
        return [Line2D([], [], color="0.2", lw=1.2, label="commanded $u_{cmd}$ (its colour)"),
                Line2D([], [], color="0.72", lw=4.0, label="applied $u$"),
                Line2D([], [], color="#444444", lw=1.4, ls="-.",
                       label="$\\pm u_{sat}$ = %.3g V" % usat)]

    def input_panel(ax, name, s, t0=None, t1=None, legend=True):
        tt = s["time_s"]
        mask = slice(None) if t0 is None else (tt >= t0) & (tt <= t1)
        tt = tt[mask]
        ucmd, uapp = s["u_cmd_V"][mask], s["u_V"][mask]
        big = len(ucmd) and np.max(np.abs(ucmd)) > 20 * usat
        tc, yc = minmax_decimate(tt, ucmd)
        ta, ya = minmax_decimate(tt, uapp)
        ax.plot(ta, ya, color="0.72", lw=4.0, solid_capstyle="butt", zorder=2)
        ax.plot(tc, yc, color=style(name)["color"], lw=1.2, zorder=3)
        for sign in (1, -1):
            ax.axhline(sign * usat, color="#444444", lw=1.4, ls="-.", zorder=5)
        peak = max(float(np.max(np.abs(ucmd))) if len(ucmd) else 0.0,
                   float(np.max(np.abs(uapp))) if len(uapp) else 0.0)
        if big:
            # Linear inside ±u_sat, logarithmic beyond: the limits and the command's size both show.
            ax.set_yscale("symlog", linthresh=usat, linscale=2.0)
            top = math.ceil(math.log10(max(np.max(np.abs(ucmd)), usat)))
            ticks = [10.0 ** k for k in range(-3, top + 1) if 10.0 ** k >= 5 * usat]
            ax.set_yticks([-t for t in reversed(ticks)] + [-usat, 0.0, usat] + ticks)
            ax.set_yticklabels(["$-10^{%d}$" % round(math.log10(t)) for t in reversed(ticks)] +
                               ["%.3g" % -usat, "0", "%.3g" % usat] +
                               ["$10^{%d}$" % round(math.log10(t)) for t in ticks])
            ax.yaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        elif 0.0 < peak < 0.5 * usat:
            ax.set_ylim(-1.25 * peak, 1.25 * peak)
            # The limits are off this scale: the panel says how far below them the signal stays.
            ax.set_title("max %.2g $u_{sat}$" % (peak / usat), loc="right", fontsize=10,
                         color="#444444")
        else:
            ax.set_ylim(-1.15 * max(peak, usat), 1.15 * max(peak, usat))
        finish_axes(ax, "u [V]" + (" (symlog)" if big else ""))
        ax.set_title(style(name)["label"], loc="left")
        if legend:
            ax.legend(handles=input_legend_handles(), loc="lower right", bbox_to_anchor=(1.0, 1.0),
                      ncol=3, frameon=False, borderaxespad=0.2, fontsize=10)

    def input_panels(axes, legend_ax, t0=None, t1=None):
        # Two columns: one legend for all panels (the command in each controller's colour).
        for ax, name in zip(axes, names):
            input_panel(ax, name, series[name], t0, t1, legend=legend_ax is None)
        if legend_ax is not None:
            legend_ax.legend(handles=input_legend_handles(), loc="center", ncol=3, frameon=False)

    fig, axes, legend_ax = panel_grid(len(names))
    input_panels(axes, legend_ax)
    fig.suptitle(title + ": control input (the command in the controller's colour)")
    save(fig, out_dir, "input")

    # Fig. 6 / Fig. 9: tracking error, linear and logarithmic.
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(FIG_WIDTH_IN, 7.0), sharex=True,
                                   constrained_layout=True)
    for name in names:
        s = series[name]
        t, y = minmax_decimate(s["time_s"], s["z1_m"] * 1e3)
        ax1.plot(t, y, color=style(name)["color"], ls=style(name)["ls"], lw=1.0,
                 label=style(name)["label"])
        e = np.abs(s["z1_m"]) * 1e3
        t, y = minmax_decimate(s["time_s"], e)
        ax2.plot(t, np.maximum(y, 1e-9), color=style(name)["color"], ls=style(name)["ls"], lw=0.8,
                 label=style(name)["label"])
    finish_axes(ax1, "error $z_1$ [mm]")
    ax1.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=3)  # above: covers nothing
    ax2.set_yscale("log")
    finish_axes(ax2, "$|z_1|$ [mm] (log)", "time [s]")
    fig.suptitle(title + ": tracking error")
    save(fig, out_dir, "error")

    # Zoom on the disturbance window, where the paper's claims are made.
    if window:
        t0, t1 = window[0] - 0.5, window[1] + 1.0
        fig, axes, legend_ax = panel_grid(len(names), top_panel=True)
        ax = axes[0]
        for name in names:
            s = series[name]
            m = (s["time_s"] >= t0) & (s["time_s"] <= t1)
            t, y = minmax_decimate(s["time_s"][m], s["z1_m"][m] * 1e3)
            ax.plot(t, y, color=style(name)["color"], ls=style(name)["ls"], lw=1.0,
                    label=style(name)["label"])
        ax.axvspan(window[0], window[1], color="#999999", alpha=0.15, lw=0, label="disturbance")
        finish_axes(ax, "error $z_1$ [mm]")
        ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=4)
        input_panels(axes[1:], legend_ax, t0, t1)
        for ax in axes[1:]:
            ax.axvspan(window[0], window[1], color="#999999", alpha=0.15, lw=0)
            ax.set_xlim(t0, t1)
        fig.suptitle(title + ": zoom on the disturbance window %g-%g s" % tuple(window))
        save(fig, out_dir, "zoom")
    print("wrote figures of %s to %s" % (title, out_dir))


def ecdf(ax, values, **kw):
    v = np.sort(values)
    ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", **kw)


def plot_study(study_dir):
    study, rows = load_study(study_dir)
    out_dir = os.path.join(study_dir, "figures")
    os.makedirs(out_dir, exist_ok=True)
    head = study["study"]
    u_sat = head["u_sat_V"]
    n = head["samples"]
    title = "%s: %d samples, seed %d" % (head["scenario"], n, head["seed"])

    fig, axes, legend_ax = legend_row_figure(5.4, cols=2)
    for name, r in rows.items():
        st = style(name)
        ecdf(axes[0], column(r, "max_abs_error_m", 1e3), color=st["color"], ls=st["ls"],
             label=st["label"])
        ecdf(axes[1], column(r, "max_abs_u_cmd_V"), color=st["color"], ls=st["ls"], label=st["label"])
    axes[0].set_xscale("log")
    finish_axes(axes[0], "share of samples", "max |z1| [mm] (log)")
    axes[1].axvline(u_sat, color="k", lw=1.2, label="u_sat")
    finish_axes(axes[1], "", "max |u_cmd| [V]")
    handles, labels = axes[1].get_legend_handles_labels()
    legend_ax.legend(handles, labels, loc="center", ncol=3)
    fig.suptitle(title + ": distributions (empirical CDF)")
    save(fig, out_dir, "mc_distributions")

    # Where each controller loses: the error against the disturbance's peak rate, which scales as
    # amplitude x frequency, and against the true/nominal valve gain.
    fig, axes, legend_ax = legend_row_figure(5.4, cols=2, sharey=True)
    nominal_kg = head["nominal"]["flow_gain_m3_per_s_V"]
    for name, r in rows.items():
        st = style(name)
        done = [x for x in r if x["completed"] == "1"]
        e = np.array([float(x["max_abs_error_m"]) * 1e3 for x in done])
        rate = np.array([float(x["amplitude_scale"]) * float(x["frequency_scale"]) for x in done])
        axes[0].scatter(rate, e, s=8, color=st["color"], label=st["label"], alpha=0.7)
        if done and "flow_gain_m3_per_s_V" in done[0]:
            kg = np.array([float(x["flow_gain_m3_per_s_V"]) / nominal_kg for x in done])
            axes[1].scatter(kg, e, s=8, color=st["color"], label=st["label"], alpha=0.7)
    axes[0].set_yscale("log")
    finish_axes(axes[0], "max |z1| [mm] (log)", "amplitude × frequency factor")
    finish_axes(axes[1], "", "true / nominal $k_g$")
    handles, labels = axes[0].get_legend_handles_labels()
    legend_ax.legend(handles, labels, loc="center", ncol=3, markerscale=2.0)
    fig.suptitle(title + ":\nerror against the drawn disturbance and valve gain")
    save(fig, out_dir, "mc_sensitivity")
    print("wrote figures of %s to %s" % (title, out_dir))


def plot_comparison(stem, study_dirs):
    """Box plots of max |z1| and max |u_cmd| for every (study, controller), over the samples that
    completed within u_sat; the samples whose command went beyond u_sat are drawn on their own
    (red triangles, their share named above the box) and the runs that stopped are counted at the
    top (black crosses): neither is hidden among a box's outliers."""
    labels, colors, groups, entries = [], [], [], []
    u_sat = None
    for d in study_dirs:
        study, rows = load_study(d)
        u_sat = study["study"]["u_sat_V"]
        groups.append((len(labels) + 1, len(labels) + len(rows), study["study"]["scenario"]))
        for name, r in rows.items():
            labels.append(style(name)["label"])
            colors.append(style(name)["color"])
            done = [x for x in r if x["completed"] == "1" and x["max_abs_u_cmd_V"] != ""]
            within = [x for x in done if float(x["max_abs_u_cmd_V"]) <= u_sat]
            beyond = [x for x in done if float(x["max_abs_u_cmd_V"]) > u_sat]
            entries.append({"within": within, "beyond": beyond, "n": len(r),
                            "stopped": len(r) - len(done)})
    fig, axes = plt.subplots(2, 1, figsize=(FIG_WIDTH_IN, 8.6), sharex=True,
                             constrained_layout=True)
    for ax, key, scale in ((axes[0], "max_abs_error_m", 1e3), (axes[1], "max_abs_u_cmd_V", 1.0)):
        data = [column(e["within"], key, scale) if e["within"] else np.array([np.nan])
                for e in entries]
        b = ax.boxplot(data, whis=(5, 95), showfliers=True, patch_artist=True,
                       flierprops={"markersize": 3})
        for patch, c in zip(b["boxes"], colors):
            patch.set_facecolor(c)
            patch.set_alpha(0.35)
        for i, e in enumerate(entries, start=1):
            if e["beyond"]:
                v = column(e["beyond"], key, scale)
                jitter = np.linspace(-0.18, 0.18, len(v)) if len(v) > 1 else np.zeros(1)
                ax.plot(i + jitter, v, "^", color="#C00000", markersize=5, ls="",
                        markerfacecolor="none")
            if e["stopped"]:
                ax.plot([i], [0.97], "x", color="k", markersize=9, transform=ax.get_xaxis_transform())
    for i, e in enumerate(entries, start=1):
        notes = []
        if e["beyond"]:
            notes.append("%.2g %% > u$_{sat}$" % (100.0 * len(e["beyond"]) / e["n"]))
        if e["stopped"]:
            notes.append("%d stopped" % e["stopped"])
        if notes:
            axes[1].annotate("\n".join(notes), xy=(i, 1.0), xycoords=("data", "axes fraction"),
                             xytext=(0, -4), textcoords="offset points", ha="center", va="top",
                             fontsize=9, color="#C00000")
    axes[0].set_yscale("log")
    finish_axes(axes[0], "max |z1| [mm] (log)")
    axes[1].axhline(u_sat, color="#444444", lw=1.4, ls="-.")
    axes[1].set_yscale("log")
    finish_axes(axes[1], "max |u_cmd| [V] (log)")
    axes[1].set_xticks(range(1, len(labels) + 1))
    axes[1].set_xticklabels(labels, rotation=90 if len(labels) > 6 else 0)
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    handles = [Patch(facecolor="0.6", alpha=0.35, edgecolor="k",
                     label="within u$_{sat}$: quartiles, 5th-95th percentile"),
               Line2D([], [], color="#C00000", marker="^", ls="", markerfacecolor="none",
                      label="command beyond u$_{sat}$"),
               Line2D([], [], color="k", marker="x", ls="", label="run stopped"),
               Line2D([], [], color="#444444", lw=1.4, ls="-.", label="u$_{sat}$ = %g V" % u_sat)]
    fig.legend(handles=handles, loc="lower center", ncol=2, bbox_to_anchor=(0.5, 1.0),
               fontsize=11, frameon=False)
    # Each study's name once, above its group of boxes, and a line between groups.
    for first, last, name in groups:
        axes[0].annotate(name, xy=((first + last) / 2.0, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(0, 4), textcoords="offset points", ha="center", va="bottom")
        if first > 1:
            for ax in axes:
                ax.axvline(first - 0.5, color="#999999", lw=0.8)
    fig.suptitle("Monte Carlo comparison")
    os.makedirs(os.path.dirname(os.path.abspath(stem)), exist_ok=True)
    save(fig, os.path.dirname(os.path.abspath(stem)), os.path.basename(stem), bbox_inches="tight")
    print("wrote %s.png, .svg and .pdf" % stem)
