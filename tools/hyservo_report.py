#!/usr/bin/env python3
"""Figures and the HTML report of hyservo runs, made from the files the simulator wrote.

    hyservo_report.py plot RESULTS_DIR...        figures of runs (CSV files and summary.json) or of
                                                 Monte Carlo studies (montecarlo.json, samples.csv)
    hyservo_report.py plot --compare STEM DIR... also one figure comparing the studies, STEM.png/.svg
    hyservo_report.py report RESULTS_ROOT OUT    one self-contained HTML page for every run under ROOT

Usually called through `hyservo plot` and `hyservo report`. Needs matplotlib (Debian:
python3-matplotlib). Nothing is recomputed: every curve is a column of a CSV file, every number
in the page comes from summary.json or check.json. Long series are decimated for drawing by
keeping the minimum and the maximum of each bin, so every spike stays visible.
"""

import base64
import csv
import html
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hyservo_compare  # noqa: E402  (installed beside this script)

FIG_WIDTH_IN = 8.0
FIG_DPI = 120
FIGURES = ["trajectory", "disturbance", "input", "error", "zoom"]
# Labels, colours and line styles of the controllers, and the metrics' labels and units, come
# from the results themselves (the `schema` block hyservo writes from its registry and metric
# table): a controller of a plugin gets its own label and style with no edit here.
STYLES = {}
METRICS = []
DASHES = {"-": "-", "--": (0, (5, 2)), ":": (0, (1, 1)), "-.": "-."}  # dashed: SRISE shows through


def learn_schema(doc):
    schema = doc.get("schema", {})
    for name, st in schema.get("controllers", {}).items():
        STYLES[name] = {"label": st["label"], "color": st["color"],
                        "ls": DASHES.get(st["line_style"], st["line_style"]),
                        "order": st.get("order", 1000)}
    if schema.get("metrics") and not METRICS:
        METRICS.extend(schema["metrics"])


def die(message, code=1):
    sys.stderr.write("hyservo_report.py: " + message + "\n")
    sys.exit(code)


try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker
    import numpy as np
except ImportError as e:  # the CLI checks first; this is for direct use
    die("matplotlib is missing (%s): install it with 'apt-get install python3-matplotlib'" % e)


def read_csv(path):
    with open(path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        data = np.array([[float(x) for x in row] for row in reader if row])
    if data.size == 0:
        data = np.zeros((0, len(header)))
    return {name: data[:, i] for i, name in enumerate(header)}


def minmax_decimate(t, y, bins=1500):
    """At most 2*bins points: per bin of samples, the min and the max, in time order."""
    n = len(t)
    if n <= 2 * bins:
        return t, y
    edges = np.linspace(0, n, bins + 1).astype(int)
    tt, yy = [], []
    for a, b in zip(edges[:-1], edges[1:]):
        if b <= a:
            continue
        seg = y[a:b]
        i_min, i_max = a + int(np.argmin(seg)), a + int(np.argmax(seg))
        for i in sorted((i_min, i_max)):
            tt.append(t[i])
            yy.append(y[i])
    return np.array(tt), np.array(yy)


def load_run(run_dir):
    summary_path = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(summary_path):
        die("%s: no summary.json (not a hyservo results folder)" % run_dir, 2)
    with open(summary_path) as f:
        summary = json.load(f)
    learn_schema(summary)
    series = {}
    for name in summary.get("controllers", {}):
        path = os.path.join(run_dir, name + ".csv")
        if os.path.isfile(path):
            series[name] = read_csv(path)
    check = None
    check_path = os.path.join(run_dir, "check.json")
    if os.path.isfile(check_path):
        with open(check_path) as f:
            check = json.load(f)
    return summary, series, check


def style(name):
    return STYLES.get(name, {"label": name, "color": "#555555", "ls": ":", "order": 1000})


def save(fig, out_dir, stem):
    fig.savefig(os.path.join(out_dir, stem + ".png"), dpi=FIG_DPI)
    fig.savefig(os.path.join(out_dir, stem + ".svg"))
    plt.close(fig)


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
    height = (2.6 if cols == 1 else 2.1) * rows + (2.4 if top_panel else 0.0) + \
        (0.3 if cols == 2 else 0.0)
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
    plt.rcParams.update({"font.size": 10, "axes.titlesize": 11, "legend.fontsize": 9})

    # Fig. 3 / Fig. 7: desired trajectory (and the positions reached).
    fig, ax = plt.subplots(figsize=(FIG_WIDTH_IN, 3.2), constrained_layout=True)
    t, y = minmax_decimate(t_all, any_run["x1d_m"] * 1e3)
    ax.plot(t, y, color="black", lw=2.0, label="desired $x_{1d}$")
    for name in names:
        s = series[name]
        t, y = minmax_decimate(s["time_s"], s["x1_m"] * 1e3)
        ax.plot(t, y, color=style(name)["color"], lw=1.0, ls="--",
                label="$x_1$, " + style(name)["label"])
    finish_axes(ax, "position [mm]", "time [s]")
    ax.set_title(title + ": desired trajectory and positions reached")
    ax.legend(loc="upper left")
    save(fig, out_dir, "trajectory")

    # Fig. 4: disturbance.
    fig, ax = plt.subplots(figsize=(FIG_WIDTH_IN, 2.6), constrained_layout=True)
    t, y = minmax_decimate(t_all, any_run["f_N"])
    ax.plot(t, y, color="black", lw=1.5)
    finish_axes(ax, "force f [N]", "time [s]")
    ax.set_title(title + ": disturbance f(t)")
    save(fig, out_dir, "disturbance")

    # Fig. 5 / Fig. 8: control input, one panel per controller, with the limits on top.
    def input_panel(ax, name, s, t0=None, t1=None, legend=True):
        tt = s["time_s"]
        mask = slice(None) if t0 is None else (tt >= t0) & (tt <= t1)
        tt = tt[mask]
        ucmd, uapp = s["u_cmd_V"][mask], s["u_V"][mask]
        big = len(ucmd) and np.max(np.abs(ucmd)) > 20 * usat
        tc, yc = minmax_decimate(tt, ucmd)
        ta, ya = minmax_decimate(tt, uapp)
        ax.plot(tc, yc, color=style(name)["color"], lw=0.8, label="commanded $u_{cmd}$")
        ax.plot(ta, ya, color="black", lw=1.2, ls=(0, (4, 2)), label="applied $u$")
        for sign in (1, -1):
            ax.axhline(sign * usat, color="#2ca02c", lw=1.4, ls="-.", zorder=5,
                       label="$\\pm u_{sat}$ = %.3g V" % usat if sign > 0 else None)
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
        finish_axes(ax, "u [V]" + (" (symlog)" if big else ""))
        ax.set_title(style(name)["label"], loc="left")
        if legend:
            ax.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, frameon=False,
                      borderaxespad=0.2)

    def input_panels(axes, legend_ax, t0=None, t1=None):
        # Two columns: one legend for all panels (the command in each controller's colour).
        for ax, name in zip(axes, names):
            input_panel(ax, name, series[name], t0, t1, legend=legend_ax is None)
        if legend_ax is not None:
            handles, labels = axes[0].get_legend_handles_labels()
            labels[0] = "commanded $u_{cmd}$ (in the controller's colour)"
            legend_ax.legend(handles, labels, loc="center", ncol=3, frameon=False)

    fig, axes, legend_ax = panel_grid(len(names))
    input_panels(axes, legend_ax)
    fig.suptitle(title + ": control input")
    save(fig, out_dir, "input")

    # Fig. 6 / Fig. 9: tracking error, linear and logarithmic.
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(FIG_WIDTH_IN, 5.2), sharex=True,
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
    ax1.legend(loc="upper left")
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
        ax.legend(loc="upper left", ncol=3)
        input_panels(axes[1:], legend_ax, t0, t1)
        for ax in axes[1:]:
            ax.axvspan(window[0], window[1], color="#999999", alpha=0.15, lw=0)
            ax.set_xlim(t0, t1)
        fig.suptitle(title + ": zoom on the disturbance window %g-%g s" % tuple(window))
        save(fig, out_dir, "zoom")
    print("wrote figures of %s to %s" % (title, out_dir))


# ---------------------------------------------------------------------------------- the report

def metric_rows():
    """(key, label, scale, unit) of every metric, from the results' schema, then the substeps."""
    rows = [(m["name"], m["label"], m["display_scale"], m["display_unit"]) for m in METRICS]
    return rows + [("substeps", "RK4 substeps per period", 1.0, "")]


def fmt(v, scale=1.0, unit=""):
    if v is None:
        return "&ndash;"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        x = v * scale
        s = ("%d" % x) if isinstance(v, int) and scale == 1.0 else ("%.4g" % x)
        return s + ((" " + unit) if unit else "")
    return html.escape(str(v))


def verdict_cell(v):
    cls = {"holds": "ok", "fails": "bad"}.get(v, "na")
    return '<td class="%s">%s</td>' % (cls, html.escape(v))


def image_tag(path, alt):
    with open(path, "rb") as f:
        data = base64.b64encode(f.read()).decode("ascii")
    return '<img alt="%s" src="data:image/png;base64,%s">' % (html.escape(alt), data)


def theory_section(check):
    if not check:
        return "<p>No theory check for this scenario (run <code>hyservo check --json</code>).</p>"
    rows = []
    th = check["theta_nominal"]
    rows.append(("&theta;<sub>n</sub> (V&middot;s&sup3;/m, V&middot;s/m, V&middot;s&sup2;/m)",
                 "%.4g, %.4g, %.4g" % (th["theta1_V_s3_per_m"], th["theta2_V_s_per_m"],
                                       th["theta3_V_s2_per_m"])))
    rows.append(("hydraulic natural frequency", fmt(check["hydraulic_natural_frequency_rad_per_s"],
                                                   unit="rad/s")))
    b = check["bound13"]
    rows.append(("bound (13): &#363; vs u<sub>sat</sub>",
                 "%s vs %s: <b>%s</b>" % (fmt(b["u_bar_V"], unit="V"), fmt(b["u_sat_V"], unit="V"),
                                          "holds" if b["holds"] else "fails")))
    if "lambda_20" in check:
        lam = check["lambda_20"]
        rows.append(("eigenvalues of &Lambda; (20)",
                     ", ".join("%.4g" % e for e in lam["eigenvalues"])))
        rows.append(("&Lambda; positive definite (Theorem 1)",
                     "<b>%s</b> (&lambda;<sub>min</sub> = %.4g)" %
                     ("yes" if lam["positive_definite"] else "no", lam["lambda_min"])))
    if "beta_condition_17" in check:
        be = check["beta_condition_17"]
        rows.append(("&sigma;<sub>1</sub>, &sigma;<sub>2</sub> (Assumption 3)",
                     "%s, %s" % (fmt(be["sigma1_V_per_s"], unit="V/s"),
                                 fmt(be["sigma2_V_per_s2"], unit="V/s&sup2;"))))
        rows.append(("&beta; vs (17)", "%s vs &beta;<sub>min</sub> = %s: <b>%s</b>" %
                     (fmt(be["beta"]), fmt(be["beta_min"]), "holds" if be["holds"] else "fails")))
    if "lyapunov_identity_22" in check:
        li = check["lyapunov_identity_22"]
        res = ", ".join("%.3g (T<sub>s</sub> = %.3g s)" % (r, t)
                        for r, t in zip(li["relative_residual"], li["periods_s"]))
        verdict = ("not applicable" if not li["applicable"]
                   else ("converges" if li["converges"] else "does not converge"))
        rows.append(("identity (22): rms residual / rms rhs", res + ": <b>%s</b>" % verdict))
    if "lambda_search" in check:
        s = check["lambda_search"]
        rows.append(("gains making &Lambda; PD (search)",
                     ("found: kr1 = %.4g, kr2 = %.4g, &gamma;1 = %.4g" % (s["kr1"], s["kr2"], s["gamma1"]))
                     if s["found_positive_definite"] else
                     "none in kr1 &isin; [%.0e, %.0e], kr2 &isin; [%.0e, %.0e] (best &lambda;<sub>min</sub> %.4g)"
                     % (s["kr1_range"][0], s["kr1_range"][1], s["kr2_range"][0], s["kr2_range"][1],
                        s["best_lambda_min"])))
    body = "".join("<tr><th>%s</th><td>%s</td></tr>" % r for r in rows)
    return "<table class='kv'>%s</table>" % body


def parameters_section(summary):
    p = summary["parameters"]
    keys = list(p["true"].keys())
    rows = "".join("<tr><th>%s</th><td>%s</td><td>%s</td></tr>" %
                   (html.escape(k), fmt(p["true"][k]), fmt(p["nominal"][k])) for k in keys)
    extra = ""
    if "flow_gain_sizing" in summary:
        g = summary["flow_gain_sizing"]
        extra = ("<p>Valve gain sized by (13): k<sub>g</sub> = %s &times; the table's %s = %s "
                 "m&sup3;/(s&middot;V); volt gains scaled by %s.</p>" %
                 (fmt(g["factor"]), fmt(g["table_flow_gain_m3_per_s_V"]),
                  fmt(g["sized_flow_gain_m3_per_s_V"]), fmt(summary.get("volt_gain_scale"))))
    sim = summary["simulation"]
    simrow = ("<p>Plant model <b>%s</b>; T<sub>s</sub> = %s s, horizon %s s, u<sub>sat</sub> = %s V, "
              "acceleration measurement: %s.</p>" %
              (html.escape(summary.get("plant_model", "")), fmt(sim["period_s"]),
               fmt(sim["horizon_s"]), fmt(sim["u_sat_V"]), html.escape(sim["acceleration"])))
    gains = ""
    for name in ordered(summary["controllers"]):
        c = summary["controllers"][name]
        if "gains" in c:
            gains += "<p>%s gains: %s</p>" % (style(name)["label"], ", ".join(
                "%s = %s" % (html.escape(k), fmt(v)) for k, v in c["gains"].items()))
    return (simrow + extra + gains +
            "<table><tr><th>parameter</th><th>true</th><th>nominal</th></tr>%s</table>" % rows)


def ordered(names):
    """SRISE first, then RISE, then any other controller."""
    return sorted(names, key=lambda n: (style(n)["order"], n))


def metrics_section(summary):
    names = ordered(summary["controllers"])
    head = "".join("<th>%s</th>" % style(n)["label"] for n in names)
    rows = ""
    for key, label, scale, unit in metric_rows():
        cells = "".join("<td>%s</td>" % fmt(summary["controllers"][n].get(key), scale, unit)
                        for n in names)
        rows += "<tr><th>%s <code>%s</code></th>%s</tr>" % (html.escape(label), key, cells)
    status = "".join("<td>%s</td>" % ("completed" if summary["controllers"][n]["completed"]
                                      else "FAILED: " + html.escape(summary["controllers"][n]["failure"]))
                     for n in names)
    rows += "<tr><th>status</th>%s</tr>" % status
    return "<table><tr><th>metric</th>%s</tr>%s</table>" % (head, rows)


def claims_section(summary):
    claims = summary.get("claims", [])
    if not claims:
        return ("<p>Not judged: the scenario does not declare that it reproduces the paper "
                "(<code>reproduces_paper</code>, docs/scenarios.md).</p>")
    rows = "".join("<tr><td>%s</td><td>%s</td>%s<td>%s</td><td class='small'>%s</td></tr>" %
                   (html.escape(c["id"]), html.escape(c["claim"]), verdict_cell(c["verdict"]),
                    html.escape(c["evidence"]), html.escape(c["criterion"])) for c in claims)
    return ("<table><tr><th>#</th><th>the paper says</th><th>verdict</th><th>the numbers</th>"
            "<th>criterion</th></tr>%s</table>" % rows)


CSS = """
body { font-family: sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #f4f4f4; font-weight: normal; }
td.ok { background: #dff3df; font-weight: bold; }
td.bad { background: #f8dada; font-weight: bold; }
td.na { background: #eeeeee; }
.small { font-size: 85%; color: #555; }
img { max-width: 100%; display: block; margin: 0.5em 0; border: 1px solid #eee; }
code { font-size: 90%; }
"""


def studies_section(root, out_path):
    """The Monte Carlo studies under ROOT (ROOT/*/montecarlo.json, ROOT/*/*/montecarlo.json)."""
    studies = []
    for pattern_depth in (1, 2):
        for dirpath, dirnames, files in os.walk(root):
            depth = os.path.relpath(dirpath, root).count(os.sep) + 1
            if dirpath != root and depth == pattern_depth and "montecarlo.json" in files:
                studies.append(dirpath)
    if not studies:
        return ""
    out = ("<h2 id='montecarlo'>Monte Carlo studies</h2><p>From <code>hyservo montecarlo</code>'s "
           "montecarlo.json; docs/robustness.md discusses them. max |z1| in mm.</p>")
    comparison = os.path.join(root, "robustness", "comparison.png")
    if os.path.isfile(comparison):
        out += "<h3>Comparison</h3>" + image_tag(comparison, "Monte Carlo comparison")
    for d in sorted(studies):
        with open(os.path.join(d, "montecarlo.json")) as f:
            mc = json.load(f)
        learn_schema(mc)
        head = mc["study"]
        rows = ""
        for name in ordered(mc["controllers"]):
            c = mc["controllers"][name]
            m = c.get("metrics", {})
            e = m.get("max_abs_error_m")
            u = m.get("max_abs_u_cmd_V")
            tv = m.get("u_cmd_variation_V_per_s")
            cells = [str(c["samples"]), str(len(c["failed_samples"])),
                     "%.1f %%" % (100 * c["exceeded_u_sat_share"])]
            cells += (["%.4g" % (1e3 * e[k]) for k in ("mean", "p50", "p95", "max")] +
                      ["#%d" % e["worst_sample"]]) if e else ["&ndash;"] * 5
            cells += ["%.4g" % u["p95"], "%.4g" % u["max"]] if u else ["&ndash;"] * 2
            cells += ["%.4g" % tv["p50"]] if tv else ["&ndash;"]
            rows += "<tr><th>%s</th>%s</tr>" % (html.escape(style(name)["label"]),
                                                "".join("<td>%s</td>" % x for x in cells))
        rel = os.path.relpath(d, root)
        out += ("<h3>%s <span class='small'>(<code>%s</code>: %d samples, seed %d)</span></h3>"
                "<table><tr><th></th><th>samples</th><th>failed</th><th>|u_cmd| &gt; u_sat</th>"
                "<th>mean</th><th>p50</th><th>p95</th><th>max</th><th>worst</th>"
                "<th>max |u_cmd| p95 V</th><th>max V</th><th>TV(u_cmd) p50 V/s</th></tr>%s</table>" %
                (html.escape(head["scenario"]), html.escape(rel), head["samples"], head["seed"], rows))
        for stem in ("mc_distributions", "mc_sensitivity"):
            png = os.path.join(d, "figures", stem + ".png")
            if os.path.isfile(png):
                out += image_tag(png, head["scenario"] + " " + stem)
    return out


def report(root, out_path):
    runs = []
    # The paper as printed first, then the rest, each alphabetically.
    for entry in sorted(os.listdir(root), key=lambda e: (not e.startswith("paper"), e)):
        d = os.path.join(root, entry)
        if os.path.isfile(os.path.join(d, "summary.json")):
            runs.append(d)
    if not runs:
        die("%s: no results folders (each holds a summary.json)" % root, 2)
    overview_rows, sections = "", ""
    claim_ids = []
    for d in runs:
        with open(os.path.join(d, "summary.json")) as f:
            for c in json.load(f).get("claims", []):
                if c["id"] not in claim_ids:
                    claim_ids.append(c["id"])
    for d in runs:
        summary, _, check = load_run(d)
        name = summary["scenario"]
        anchor = html.escape(name)
        claims = summary.get("claims", [])
        by_id = {c["id"]: c["verdict"] for c in claims}
        cells = ("".join(verdict_cell(by_id.get(i, "not evaluated")) for i in claim_ids) if claims
                 else "<td class='na' colspan='%d'>not a reproduction of the paper: metrics only"
                      "</td>" % max(1, len(claim_ids)))
        overview_rows += "<tr><th><a href='#%s'>%s</a></th>%s</tr>" % (anchor, anchor, cells)
        figs = ""
        for stem in FIGURES:
            png = os.path.join(d, "figures", stem + ".png")
            if os.path.isfile(png):
                rel = os.path.relpath(os.path.join(d, "figures", stem + ".svg"),
                                      os.path.dirname(os.path.abspath(out_path)))
                figs += ("<h4>%s <span class='small'>(<code>figures/%s.png</code>; "
                         "<a href='%s'>SVG</a>)</span></h4>%s" %
                         (stem, stem, html.escape(rel), image_tag(png, name + " " + stem)))
        sections += (
            "<h2 id='%s'>%s</h2><p>%s</p>"
            "<h3>The paper's claims</h3>%s"
            "<h3>Metrics</h3>%s"
            "<h3>Theory checks (<code>hyservo check</code>)</h3>%s"
            "<h3>Parameters as run</h3>%s"
            "<h3>Figures</h3>%s" %
            (anchor, anchor, html.escape(summary.get("description", "")), claims_section(summary),
             metrics_section(summary), theory_section(check), parameters_section(summary),
             figs or "<p>No figures (run <code>hyservo plot</code>).</p>"))
    sections += studies_section(root, out_path)
    compared = hyservo_compare.collect(root)
    if len(compared["controllers"]) > 0:
        sections += ("<h2 id='controllers'>Every controller on every run and study</h2>"
                     "<p>max |z1| in mm; for each Monte Carlo study the mean, p95 and worst over "
                     "its samples and the share of samples whose command went beyond "
                     "u<sub>sat</sub> (<code>tools/hyservo_compare.py</code>, "
                     "docs/controllers.md).</p>" + hyservo_compare.html_table(compared, html.escape))
    head = "".join("<th>claim %s</th>" % html.escape(i) for i in (claim_ids or []))
    page = (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>hyservo report</title>"
        "<style>%s</style></head><body>"
        "<h1>hyservo: the paper's claims, run by run</h1>"
        "<p>Saturated RISE (SRISE) against RISE on the hydraulic servo of Bai et al. Every number "
        "and curve comes from the files <code>hyservo run</code> and <code>hyservo check</code> "
        "wrote in <code>%s</code>; the criteria behind each verdict are listed with it. See "
        "docs/paper-reproduction.md for the discussion.</p>"
        "<table><tr><th>scenario</th>%s</tr>%s</table>"
        "<p class='small'>Claims: 1 SRISE keeps |u| &le; u<sub>sat</sub>; 2 RISE saturates when the "
        "disturbance acts; 3 SRISE error significantly smaller; 4 SRISE error shows no "
        "fluctuations under the disturbance, RISE's does; 5a the error decays; 5b Theorem 1's "
        "conditions hold.</p>%s</body></html>" %
        (CSS, html.escape(os.path.abspath(root)), head, overview_rows, sections))
    tmp = out_path + ".tmp%d" % os.getpid()
    with open(tmp, "w") as f:
        f.write(page)
    os.replace(tmp, out_path)
    print("wrote %s (%d scenarios)" % (out_path, len(runs)))


# ---------------------------------------------------------------------------- Monte Carlo studies


def load_study(study_dir):
    with open(os.path.join(study_dir, "montecarlo.json")) as f:
        study = json.load(f)
    learn_schema(study)
    rows = {}
    with open(os.path.join(study_dir, "samples.csv"), newline="") as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["controller"], []).append(r)
    return study, rows


def column(rows, name, scale=1.0):
    return np.array([float(r[name]) * scale for r in rows if r[name] != "" and r["completed"] == "1"])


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

    fig, axes = plt.subplots(1, 2, figsize=(FIG_WIDTH_IN, 3.4))
    for name, r in rows.items():
        st = style(name)
        ecdf(axes[0], column(r, "max_abs_error_m", 1e3), color=st["color"], ls=st["ls"],
             label=st["label"])
        ecdf(axes[1], column(r, "max_abs_u_cmd_V"), color=st["color"], ls=st["ls"], label=st["label"])
    axes[0].set_xscale("log")
    finish_axes(axes[0], "share of samples", "max |z1| over the run [mm] (log)")
    axes[1].axvline(u_sat, color="k", lw=1.2, label="u_sat")
    finish_axes(axes[1], "share of samples", "max |u_cmd| over the run [V]")
    axes[0].legend(loc="lower right", fontsize=8)
    axes[1].legend(loc="lower right", fontsize=8)
    fig.suptitle(title + ": distributions (empirical CDF)", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, "mc_distributions")

    # Where each controller loses: the error against the disturbance's peak rate, which scales as
    # amplitude x frequency, and against the true/nominal valve gain.
    fig, axes = plt.subplots(1, 2, figsize=(FIG_WIDTH_IN, 3.4), sharey=True)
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
    finish_axes(axes[0], "max |z1| [mm] (log)", "disturbance amplitude x frequency factor")
    finish_axes(axes[1], "", "true k_g / nominal k_g")
    axes[0].legend(fontsize=8)
    fig.suptitle(title + ": error against the drawn disturbance and valve gain", fontsize=10)
    fig.tight_layout()
    save(fig, out_dir, "mc_sensitivity")
    print("wrote figures of %s to %s" % (title, out_dir))


def plot_comparison(stem, study_dirs):
    """Box plots of max |z1| and max |u_cmd| for every (study, controller)."""
    labels, errors, inputs, colors, groups = [], [], [], [], []
    u_sat = None
    for d in study_dirs:
        study, rows = load_study(d)
        u_sat = study["study"]["u_sat_V"]
        groups.append((len(labels) + 1, len(labels) + len(rows), study["study"]["scenario"]))
        for name, r in rows.items():
            labels.append(style(name)["label"])
            errors.append(column(r, "max_abs_error_m", 1e3))
            inputs.append(column(r, "max_abs_u_cmd_V"))
            colors.append(style(name)["color"])
    fig, axes = plt.subplots(2, 1, figsize=(FIG_WIDTH_IN, 6.0), sharex=True)
    for ax, data in ((axes[0], errors), (axes[1], inputs)):
        b = ax.boxplot(data, whis=(5, 95), showfliers=True, patch_artist=True,
                       flierprops={"markersize": 3})
        for patch, c in zip(b["boxes"], colors):
            patch.set_facecolor(c)
            patch.set_alpha(0.35)
    axes[0].set_yscale("log")
    finish_axes(axes[0], "max |z1| [mm] (log)")
    axes[1].axhline(u_sat, color="k", lw=1.2)
    axes[1].text(0.6, u_sat, " u_sat", va="bottom", fontsize=8)
    finish_axes(axes[1], "max |u_cmd| [V]")
    axes[1].set_xticks(range(1, len(labels) + 1))
    axes[1].set_xticklabels(labels, fontsize=7, rotation=90 if len(labels) > 12 else 0)
    # Each study's name once, under its group of boxes, and a line between groups.
    for first, last, name in groups:
        axes[1].annotate(name, xy=((first + last) / 2.0, 0), xycoords=("data", "axes fraction"),
                         xytext=(0, -24), textcoords="offset points", ha="center", va="top",
                         fontsize=8)
        if first > 1:
            for ax in axes:
                ax.axvline(first - 0.5, color="#999999", lw=0.8)
    fig.suptitle("Monte Carlo comparison (box: quartiles, whiskers: 5th-95th percentile)",
                 fontsize=10)
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(stem)), exist_ok=True)
    fig.savefig(stem + ".png", dpi=FIG_DPI)
    fig.savefig(stem + ".svg")
    plt.close(fig)
    print("wrote %s.png and %s.svg" % (stem, stem))


def main(argv):
    if len(argv) >= 2 and argv[0] == "plot":
        dirs, compare = argv[1:], None
        if dirs[0] == "--compare":
            if len(dirs) < 3:
                die("plot --compare STEM needs study folders", 2)
            compare, dirs = dirs[1], dirs[2:]
        for d in dirs:
            if os.path.isfile(os.path.join(d, "montecarlo.json")):
                plot_study(d)
            else:
                plot_run(d)
        if compare:
            studies = [d for d in dirs if os.path.isfile(os.path.join(d, "montecarlo.json"))]
            if not studies:
                die("plot --compare: none of the folders holds a montecarlo.json", 2)
            plot_comparison(compare, studies)
        return 0
    if len(argv) in (2, 3) and argv[0] == "report":
        report(argv[1], argv[2] if len(argv) == 3 else os.path.join(argv[1], "report.html"))
        return 0
    sys.stderr.write(__doc__)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
