#!/usr/bin/env python3
"""The report's sections of the studies: the Monte Carlo studies (their montecarlo.json and
figures), and the saturation and unmodeled-dynamics studies (the figures and tables that
scripts/benchmark-figures.sh drew from the benchmark's steps into ROOT/saturation/ and
ROOT/unmodeled-dynamics/). Nothing is recomputed here.
"""
import html
import os

from hyservo_results import learn_schema, ordered, read_json, style


def markdown_table(path, escape):
    """The first Markdown table of the file at PATH as an HTML table ('' if there is none).
    Cells may hold HTML entities (&#124; for a '|'): they are decoded, then escaped."""
    with open(path) as f:
        lines = [line.strip() for line in f if line.strip().startswith("|")]
    if len(lines) < 2:
        return ""

    def cells(line):
        return [html.unescape(c.strip()) for c in line.strip("|").split("|")]

    head = "".join("<th>%s</th>" % escape(c) for c in cells(lines[0]))
    body = "".join("<tr>%s</tr>" % "".join("<td>%s</td>" % escape(c) for c in cells(line))
                   for line in lines[2:])
    return "<table><tr>%s</tr>%s</table>" % (head, body)


def _figures(d, stems, image_tag, what):
    out = ""
    for stem in stems:
        png = os.path.join(d, stem + ".png")
        if os.path.isfile(png):
            out += ("<h4>%s <span class='small'>(<code>%s.png</code>, <code>.svg</code>, "
                    "<code>.pdf</code>)</span></h4>%s" % (stem, stem, image_tag(png, what + stem)))
    return out


def _table(d, name, escape):
    path = os.path.join(d, name)
    return markdown_table(path, escape) if os.path.isfile(path) else ""


def montecarlo_section(root, image_tag, escape):
    """The Monte Carlo studies under ROOT, up to three folders down (ROOT/*/montecarlo.json, ...,
    the benchmark's ROOT/benchmark/steps/*/montecarlo.json)."""
    studies = []
    for pattern_depth in (1, 2, 3):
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
        mc = read_json(os.path.join(d, "montecarlo.json"))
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
            rows += "<tr><th>%s</th>%s</tr>" % (escape(style(name)["label"]),
                                                "".join("<td>%s</td>" % x for x in cells))
        rel = os.path.relpath(d, root)
        out += ("<h3>%s <span class='small'>(<code>%s</code>: %d samples, seed %d)</span></h3>"
                "<table><tr><th></th><th>samples</th><th>failed</th><th>|u_cmd| &gt; u_sat</th>"
                "<th>mean</th><th>p50</th><th>p95</th><th>max</th><th>worst</th>"
                "<th>max |u_cmd| p95 V</th><th>max V</th><th>TV(u_cmd) p50 V/s</th></tr>%s</table>" %
                (escape(head["scenario"]), escape(rel), head["samples"], head["seed"], rows))
        for stem in ("mc_distributions", "mc_sensitivity"):
            png = os.path.join(d, "figures", stem + ".png")
            if os.path.isfile(png):
                out += image_tag(png, head["scenario"] + " " + stem)
    return out


def saturation_section(root, image_tag, escape):
    """ROOT/saturation: the sweep of the initial error (sweep.png, sweep.md) and RISE's windup
    (windup.md); '' when the folder is not there."""
    d = os.path.join(root, "saturation")
    if not os.path.isdir(d):
        return ""
    out = ("<h2 id='saturation'>Saturation</h2><p>The benchmark's saturation steps "
           "(<code>benchmarks/hyservo.toml</code>): every controller against the initial position "
           "error on the two saturation scenarios, with the valve limit as shipped and lifted to "
           "1000 V (the controller's own demand), 5 s each; docs/saturation.md discusses them. "
           "Drawn by <code>scripts/benchmark-figures.sh</code> into <code>saturation/</code>.</p>")
    out += _figures(d, ("sweep",), image_tag, "saturation ")
    sweep = _table(d, "sweep.md", escape)
    if sweep:
        out += ("<details><summary>The sweep's numbers (<code>saturation/sweep.md</code>)"
                "</summary>%s</details>" % sweep)
    windup = _table(d, "windup.md", escape)
    if windup:
        out += ("<h3>RISE's integral windup</h3><p>The peak |integral| of (24) with the limit as "
                "shipped over the same peak with it lifted (1 = no windup), "
                "<code>saturation/windup.md</code>.</p>" + windup)
    return out


def unmodeled_section(root, image_tag, escape):
    """ROOT/unmodeled-dynamics: the spool-bandwidth, Coulomb-friction and area-ratio sweeps
    (their figures and sweeps.md); '' when the folder is not there."""
    d = os.path.join(root, "unmodeled-dynamics")
    if not os.path.isdir(d):
        return ""
    out = ("<h2 id='unmodeled'>Unmodeled dynamics</h2><p>The benchmark's sweeps of what the design "
           "model (5) leaves out (<code>benchmarks/hyservo.toml</code>): the spool's bandwidth, "
           "Coulomb friction, and the single-rod cylinder's area ratio, every controller keeping "
           "(5); docs/unmodeled-dynamics.md discusses them. A run that left the pressure envelope "
           "is marked x.</p>")
    table = _table(d, "sweeps.md", escape)
    if table:
        out += "<h3>The spool sweep per controller</h3>" + table
    out += _figures(d, ("spool_sweep", "coulomb_sweep", "area_ratio_sweep"), image_tag,
                    "unmodeled dynamics ")
    return out
