#!/usr/bin/env python3
"""Figures and the HTML report of hyservo runs, made from the files the simulator wrote.

    hyservo_report.py plot RESULTS_DIR...        figures of runs (CSV files and summary.json) or of
                                                 Monte Carlo studies (montecarlo.json, samples.csv)
    hyservo_report.py plot --compare STEM DIR... also one figure comparing the studies, STEM.png/.svg
    hyservo_report.py report RESULTS_ROOT OUT    one self-contained HTML page for every run under ROOT

Usually called through `hyservo plot` and `hyservo report`. The figures are hyservo_figures.py's
(matplotlib; Debian: python3-matplotlib), the files are read by hyservo_results.py, the table of
every controller is hyservo_compare.py's; all four are installed side by side. Nothing is
recomputed: every number in the page comes from summary.json, check.json or montecarlo.json.
"""

import base64
import html
import json
import os
import signal
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import hyservo_compare  # noqa: E402  (installed beside this script)
from hyservo_results import (FIGURES, METRICS, Stopped, die, load_run,  # noqa: E402
                             ordered, read_json, stop_on_signals, style, write_atomically)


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


# Embedded figures are the PNGs scaled to this width and reduced to a palette of this many colours
# (line plots need few), so that the page stays small; the full-size PNG, SVG and PDF stay in the
# run's figures/ folder.
EMBED_WIDTH_PX = 840
EMBED_COLOURS = 32


def embedded_png(path):
    """The PNG at `path`, made smaller for the page with Pillow (a dependency of matplotlib); as it
    is when Pillow is missing."""
    try:
        import io

        from PIL import Image
    except ImportError:
        with open(path, "rb") as f:
            return f.read()
    with Image.open(path) as im:
        im = im.convert("RGB")
        if im.width > EMBED_WIDTH_PX:
            height = round(im.height * EMBED_WIDTH_PX / im.width)
            im = im.resize((EMBED_WIDTH_PX, height), Image.LANCZOS)
        im = im.quantize(colors=EMBED_COLOURS, method=Image.FASTOCTREE)
        buf = io.BytesIO()
        im.save(buf, format="PNG", optimize=True)
        return buf.getvalue()


def image_tag(path, alt):
    data = base64.b64encode(embedded_png(path)).decode("ascii")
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
    if "lambda_20_bounds" in check:
        lb = check["lambda_20_bounds"]
        upper = lb["g_upper_34_45_minors"]
        rows.append(("&Lambda; (20) analytically: g = &gamma;1&middot;kr1",
                     "needs g &gt; %.4g (minor (1,5))" % lb["g_lower_15_minor"] +
                     (" and g &lt; %.4g (minors (3,4), (4,5)): <b>%s</b>" %
                      (upper, "no gains make &Lambda; PD" if lb["no_positive_definite_gains"]
                       else "interval open (necessary only)") if upper is not None
                      else ": no upper cap proven")))
    if "lambda_search" in check:
        s = check["lambda_search"]
        rows.append(("gains making &Lambda; PD (search, cross-check)",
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
table { border-collapse: collapse; margin: 0.5em 0 1em; display: block; max-width: 100%;
        overflow-x: auto; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #f4f4f4; font-weight: normal; }
td.ok { background: #dff3df; font-weight: bold; }
td.bad { background: #f8dada; font-weight: bold; }
td.na { background: #eeeeee; }
.small { font-size: 85%; color: #555; }
img { max-width: 100%; display: block; margin: 0.5em 0; border: 1px solid #eee; }
code { font-size: 90%; }
details { margin: 0.5em 0 1em; }
summary { cursor: pointer; font-weight: bold; }
nav ul { columns: 2; }
"""


def run_section(d, claim_ids):
    """(overview row, section, (anchor, name)) of the run in folder d."""
    summary, _, check = load_run(d, with_series=False)
    name = summary["scenario"]
    anchor = "run-" + html.escape(name)
    claims = summary.get("claims", [])
    by_id = {c["id"]: c["verdict"] for c in claims}
    cells = ("".join(verdict_cell(by_id.get(i, "not evaluated")) for i in claim_ids) if claims
             else "<td class='na' colspan='%d'>not a reproduction of the paper: metrics only"
                  "</td>" % max(1, len(claim_ids)))
    row = "<tr><th><a href='#%s'>%s</a></th>%s</tr>" % (anchor, html.escape(name), cells)
    figs = ""
    for stem in FIGURES:
        png = os.path.join(d, "figures", stem + ".png")
        if os.path.isfile(png):
            figs += ("<h4>%s <span class='small'>(<code>figures/%s.png</code>, "
                     "<code>.svg</code>, <code>.pdf</code> in the run's folder)</span></h4>%s" %
                     (stem, stem, image_tag(png, name + " " + stem)))
    section = (
        "<h2 id='%s'>%s</h2><p>%s</p>"
        "<h3>The paper's claims</h3>%s"
        "<h3>Metrics</h3>%s"
        "<h3>Theory checks (<code>hyservo check</code>)</h3>%s"
        "<details><summary>Parameters as run</summary>%s</details>"
        "<h3>Figures</h3>%s" %
        (anchor, html.escape(name), html.escape(summary.get("description", "")),
         claims_section(summary), metrics_section(summary), theory_section(check),
         parameters_section(summary),
         figs or "<p>No figures (run <code>hyservo plot</code>).</p>"))
    return row, section, (anchor, name)


PAGE_START = "<!DOCTYPE html><html><head><meta charset='utf-8'><title>hyservo report</title>"


def check_replaceable(out_path):
    """The page replaces only an earlier page of this tool: a file of anything else at --out
    (`--out thesis.tex`, a typo) ends the command, nothing written."""
    if os.path.isdir(out_path):
        die("report: %s is a folder; --out names the page's file" % out_path, 2)
    if not os.path.lexists(out_path):
        return
    try:
        with open(out_path, "rb") as f:
            start = f.read(len(PAGE_START))
    except OSError as e:
        die("report: %s exists and cannot be read (%s): not replaced" % (out_path, e), 2)
    if start != PAGE_START.encode():
        die("report: %s exists and is not a hyservo report: not replaced (remove it or give "
            "another --out)" % out_path, 2)


def report(root, out_path):
    check_replaceable(out_path)
    runs = []
    # The paper as printed first, then the rest, each alphabetically.
    for entry in sorted(os.listdir(root), key=lambda e: (not e.startswith("paper"), e)):
        d = os.path.join(root, entry)
        if os.path.isfile(os.path.join(d, "summary.json")):
            runs.append(d)
    if not runs:
        die("%s: no results folders (each holds a summary.json)" % root, 2)
    claim_ids = []
    for d in runs:
        for c in read_json(os.path.join(d, "summary.json")).get("claims", []):
            if c["id"] not in claim_ids:
                claim_ids.append(c["id"])
    from hyservo_scorecard import scorecard_section
    scorecard = scorecard_section(root, html.escape)
    overview_rows, sections, toc = "", "", []
    if scorecard:
        toc.append(("scorecard", "Scorecard"))
    toc.append(("overview", "Overview: the paper's claims"))
    for d in runs:
        row, section, entry = run_section(d, claim_ids)
        overview_rows += row
        sections += section
        toc.append(entry)
    from hyservo_bode import frequency_section
    from hyservo_study_sections import montecarlo_section, saturation_section, unmodeled_section
    for anchor, title, section in (
            ("montecarlo", "Monte Carlo studies", montecarlo_section),
            ("freqresp", "Frequency response and margins", frequency_section),
            ("saturation", "Saturation", saturation_section),
            ("unmodeled", "Unmodeled dynamics", unmodeled_section)):
        text = section(root, image_tag, html.escape)
        if text:
            sections += text
            toc.append((anchor, title))
    compared = hyservo_compare.collect(root)
    if compared["controllers"]:
        sections += ("<h2 id='controllers'>Every controller on every run and study</h2>"
                     "<p>max |z1| in mm; for each Monte Carlo study the mean, p95 and worst over "
                     "its samples and the share of samples whose command went beyond "
                     "u<sub>sat</sub> (<code>tools/hyservo_compare.py</code>, "
                     "docs/controllers.md).</p>" + hyservo_compare.html_table(compared, html.escape))
        toc.append(("controllers", "Every controller on every run and study"))
    head = "".join("<th>claim %s</th>" % html.escape(i) for i in claim_ids)
    contents = "".join("<li><a href='#%s'>%s</a></li>" % (a, html.escape(t)) for a, t in toc)
    # The folder by its own name only: the page says nothing about the machine it was made on.
    folder = os.path.basename(os.path.normpath(os.path.abspath(root)))
    page = (
        PAGE_START +
        "<style>%s</style></head><body>"
        "<h1>hyservo: the paper's claims, run by run</h1>"
        "<p>Saturated RISE (SRISE) against RISE and the other controllers on the hydraulic servo "
        "of Bai et al. Every number and curve comes from the files <code>hyservo run</code>, "
        "<code>hyservo check</code> and <code>hyservo montecarlo</code> wrote in the results "
        "folder <code>%s</code>; the criteria behind each verdict are listed with it. See "
        "docs/paper-reproduction.md for the discussion.</p>"
        "<nav><h2>Contents</h2><ul>%s</ul></nav>%s"
        "<h2 id='overview'>Overview: the paper's claims</h2>"
        "<table><tr><th>scenario</th>%s</tr>%s</table>"
        "<p class='small'>Claims: 1 SRISE keeps |u| &le; u<sub>sat</sub>; 2 RISE saturates when the "
        "disturbance acts; 3 SRISE error significantly smaller; 4 SRISE error shows no "
        "fluctuations under the disturbance, RISE's does; 5a the error decays; 5b Theorem 1's "
        "conditions hold.</p>%s</body></html>" %
        (CSS, html.escape(folder), contents, scorecard, head, overview_rows, sections))
    def write(tmp):
        with open(tmp, "w") as f:
            f.write(page)
    write_atomically(out_path, write)
    print("wrote %s (%d scenarios, %.2f MB)" % (out_path, len(runs), len(page) / 1e6))


def main(argv):
    if len(argv) >= 2 and argv[0] == "plot":
        from hyservo_figures import plot_comparison, plot_run, plot_study
        dirs, compare = argv[1:], None
        if dirs[0] == "--compare":
            if len(dirs) < 3:
                die("plot --compare STEM needs study folders", 2)
            compare, dirs = dirs[1], dirs[2:]
        for d in dirs:
            if os.path.isfile(os.path.join(d, "freqresp.json")):
                from hyservo_bode import plot_bode
                plot_bode(d)
            elif os.path.isfile(os.path.join(d, "identify.json")):
                from hyservo_identify import plot_identification
                plot_identification(d)
            elif os.path.isfile(os.path.join(d, "montecarlo.json")):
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
    stop_on_signals()
    try:
        sys.exit(main(sys.argv[1:]))
    except Stopped as e:
        sys.stderr.write("hyservo %s: interrupted by %s; the file being written was discarded "
                         "(files finished before it are in place)\n" %
                         (sys.argv[1] if len(sys.argv) > 1 else "report",
                          "SIGINT" if e.signum == signal.SIGINT else "SIGTERM"))
        sys.exit(128 + e.signum)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as e:
        # A file of the right name and the wrong content, found past the readers' checks: one
        # line saying what, never a traceback.
        die("%s: the folders given hold a file hyservo did not write as it is (%s: %s)" %
            (" ".join(sys.argv[2:]), type(e).__name__, e), 2)
