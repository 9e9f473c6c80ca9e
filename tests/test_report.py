#!/usr/bin/env python3
"""End-to-end test of `hyservo plot` and `hyservo report` on a small run.

    test_report.py PATH/TO/hyservo SOURCE_DIR

Checks that the figures exist, are valid PNG (of the stated pixel size) and SVG, that the
decimation keeps every extreme, and that the report names every figure, every metric of
summary.json and every claim verdict. Uses only the standard library (and the tool's script).
"""
import importlib.util
import json
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

hyservo, src = sys.argv[1], sys.argv[2]
passed = failed = 0


def check(what, ok):
    global passed, failed
    if ok:
        passed += 1
    else:
        failed += 1
        print("FAIL: " + what)


def run(*args):
    p = subprocess.run([hyservo] + list(args), capture_output=True, text=True)
    return p.returncode, p.stdout + p.stderr


with tempfile.TemporaryDirectory() as tmp:
    # A small run: consistent Case 1 cut to 13 s (through the disturbance window).
    text = open(os.path.join(src, "scenarios", "consistent-case1.toml")).read()
    text = text.replace('horizon_s = 20.0                        # "0-20 s" [s]',
                        "horizon_s = 13.0")
    scen = os.path.join(tmp, "small.toml")
    open(scen, "w").write(text)
    root = os.path.join(tmp, "results")
    run_dir = os.path.join(root, "small")
    code, out = run("run", scen, "--out", run_dir, "--quiet")
    check("run exit 0: " + out, code == 0)
    code, out = run("check", scen, "--json", "--no-identity")
    check("check exit 0", code == 0)
    open(os.path.join(run_dir, "check.json"), "w").write(out)

    code, out = run("plot", run_dir)
    check("plot exit 0: " + out, code == 0)
    figures = ["trajectory", "disturbance", "input", "error", "zoom"]
    for stem in figures:
        png = os.path.join(run_dir, "figures", stem + ".png")
        svg = os.path.join(run_dir, "figures", stem + ".svg")
        check(stem + ".png exists", os.path.isfile(png))
        check(stem + ".svg exists", os.path.isfile(svg))
        if os.path.isfile(png):
            head = open(png, "rb").read(24)
            check(stem + ".png signature", head[:8] == b"\x89PNG\r\n\x1a\n")
            width, height = struct.unpack(">II", head[16:24])
            check(stem + ".png is 1400 px wide (7 in at 200 dpi), got %d" % width, width == 1400)
            check(stem + ".png has a sane height, got %d" % height, 400 <= height <= 2 * width)
        pdf = os.path.join(run_dir, "figures", stem + ".pdf")
        check(stem + ".pdf beside it", os.path.isfile(pdf) and open(pdf, "rb").read(5) == b"%PDF-")
        if os.path.isfile(svg):
            tree = ET.parse(svg).getroot()
            check(stem + ".svg is SVG", tree.tag.endswith("svg"))
            check(stem + ".svg is 504 pt wide, got " + tree.get("width", ""),
                  tree.get("width", "").startswith("504"))

    # SIGTERM to hyservo alone while the figures are drawn: passed on to the tool, exit 143, no
    # temporary left and every figure in place whole (they were written in place, and a plot
    # stopped part way exited 1 with a traceback, or 0 when only hyservo got the signal).
    stopped_dir = os.path.join(tmp, "stopped")
    shutil.copytree(run_dir, stopped_dir, ignore=shutil.ignore_patterns("figures"))
    p = subprocess.Popen([hyservo, "plot", stopped_dir], stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    fig_dir = os.path.join(stopped_dir, "figures")
    for _ in range(3000):
        if os.path.isdir(fig_dir) and any(f.endswith(".png") for f in os.listdir(fig_dir)):
            break
        time.sleep(0.01)
    p.send_signal(signal.SIGTERM)
    out = p.communicate()[0]
    check("plot stopped by SIGTERM: exit 143, got %d: %s" % (p.returncode, out),
          p.returncode == 143 and "interrupted by SIGTERM" in out and "Traceback" not in out)
    left = sorted(os.listdir(fig_dir)) if os.path.isdir(fig_dir) else []
    check("plot stopped: no temporary left: %s" % left, not any(f.startswith(".") for f in left))
    for f in (f for f in left if f.endswith(".png")):
        data = open(os.path.join(fig_dir, f), "rb").read()
        check("plot stopped: %s whole" % f, data[:8] == b"\x89PNG\r\n\x1a\n" and
              data[-8:-4] == b"IEND")

    # A frequency response: its Bode figures and its section of the report.
    fr_dir = os.path.join(root, "freqresp-small")
    code, out = run("freqresp", scen, "--controller", "pid,srise", "--per-decade", "3",
                    "--to-Hz", "100", "--settle-s", "1", "--out", fr_dir)
    check("freqresp exit 0: " + out, code == 0)
    code, out = run("plot", fr_dir)
    check("plot of a freqresp folder exit 0: " + out, code == 0)
    for stem in ("bode_loop", "bode_sensitivity", "bode_plant"):
        png = os.path.join(fr_dir, "figures", stem + ".png")
        ok = os.path.isfile(png)
        check(stem + ".png exists", ok)
        if ok:
            width = struct.unpack(">II", open(png, "rb").read(24)[16:24])[0]
            check(stem + ".png is 1400 px wide, got %d" % width, width == 1400)
        check(stem + ".pdf beside it", os.path.isfile(os.path.join(fr_dir, "figures", stem + ".pdf")))

    # An identification: its fit and residual figures (the folder is outside ROOT: the report
    # has no section for it).
    id_root = tempfile.mkdtemp(prefix="hyservo_identify_")
    log = os.path.join(id_root, "log.csv")
    code, out = run("excite", "--duration-s", "2", "--respond", "--out", log)
    check("excite exit 0: " + out, code == 0)
    code, out = run("identify", log, "--out", os.path.join(id_root, "id"), "--quiet")
    check("identify exit 0: " + out, code == 0)
    code, out = run("plot", os.path.join(id_root, "id"))
    check("plot of an identify folder exit 0: " + out, code == 0)
    for stem in ("identify_fit", "identify_residuals"):
        for ext in ("png", "svg", "pdf"):
            check(stem + "." + ext + " exists",
                  os.path.isfile(os.path.join(id_root, "id", "figures", stem + "." + ext)))
    shutil.rmtree(id_root)

    # A benchmark folder in the root: its scorecard heads the report.
    code, out = run("benchmark", os.path.join(src, "tests", "data", "benchmark-short.toml"),
                    "--out", os.path.join(root, "benchmark"), "--quiet")
    check("benchmark exit 0: " + out, code == 0)

    code, out = run("report", root)
    check("report exit 0: " + out, code == 0)
    page = open(os.path.join(root, "report.html")).read()
    # --out replaces an earlier page, never a file of anything else (it overwrote thesis.tex).
    code, out = run("report", root, "--out", os.path.join(root, "report.html"))
    check("report replaces its earlier page: " + out, code == 0)
    thesis = os.path.join(tmp, "thesis.tex")
    open(thesis, "w").write("my thesis\n")
    code, out = run("report", root, "--out", thesis)
    check("report refuses to replace another file: %d %s" % (code, out),
          code == 2 and "thesis.tex exists and is not a hyservo report: not replaced" in out and
          open(thesis).read() == "my thesis\n")
    card = json.load(open(os.path.join(root, "benchmark", "scorecard.json")))
    check("report has the scorecard first",
          "<h2 id='scorecard'>Scorecard</h2>" in page and
          page.index("id='scorecard'") < page.index("id='overview'"))
    check("report's scorecard: a row per controller, each cell linking to its step",
          all("<tr><td>%s</td>" % c in page for c in card["controllers"]) and
          page.count("href='benchmark/steps/") == len(card["controllers"]) * len(card["scores"]))
    check("report's scorecard: the numbers of scorecard.json",
          "%.4g" % card["table"]["pid"]["robust_p95"] in page)
    summary = json.load(open(os.path.join(run_dir, "summary.json")))
    for stem in figures:
        check("report names figures/%s.png" % stem, "figures/%s.png" % stem in page)
    check("report inlines images (the run's and the loop's Bode plot)",
          page.count("data:image/png;base64,") == len(figures) + 1)
    check("report has the frequency-response section with both rows",
          "<h2 id='freqresp'>Frequency response and margins</h2>" in page and
          "<td>measured</td>" in page and "<td>linear</td>" in page)
    for name, c in summary["controllers"].items():
        for key in c:
            # gains and the controller's own facts (SRISE's bound13, ARC's box) are not metrics
            if key in ("failure", "completed") or isinstance(c[key], (dict, list)):
                continue
            check("report names metric %s" % key, key in page)
    for c in summary["claims"]:
        check("report states claim %s" % c["id"], c["evidence"].replace("&", "&amp;") in page)
    check("report shows the theory checks", "eigenvalues of &Lambda;" in page)
    check("report has no network references", "http://" not in page and "https://" not in page)
    check("report says nothing of the machine's paths", tmp not in page and src not in page)
    # In-page anchors, and the scorecard's links to its steps' folders beside the page.
    check("report links nothing outside its results folder (images inlined)",
          all(h.startswith("#") or (h.startswith("benchmark/steps/") and ".." not in h)
              for h in re.findall(r"href='([^']*)'", page)))
    check("report has a table of contents", "<nav><h2>Contents</h2>" in page and
          "href='#run-%s'" % summary["scenario"] in page)
    check("report's parameters are collapsible", "<details><summary>Parameters as run" in page)
    check("report is small: %d bytes" % len(page), len(page) < 1.5e6)

    # Every pair of controllers can be told apart in greyscale: another line style, or a
    # luminance at least 0.2 apart (Rec. 601 luma of the registry's colours).
    def luma(colour):
        r, g, b = (int(colour[i:i + 2], 16) / 255.0 for i in (1, 3, 5))
        return 0.299 * r + 0.587 * g + 0.114 * b
    styles = summary["schema"]["controllers"]
    names = sorted(styles)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            sa, sb = styles[a], styles[b]
            check("%s and %s differ in style or in grey" % (a, b),
                  sa["line_style"] != sb["line_style"] or
                  abs(luma(sa["color"]) - luma(sb["color"])) >= 0.2)

    # A real browser renders the page: the screenshot is not blank and every image loaded.
    browser = shutil.which("chromium")
    check("chromium is installed (test.sh installs it)", browser is not None)
    if browser:
        shot = os.path.join(tmp, "shot.png")
        url = "file://" + os.path.join(root, "report.html")
        flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
        subprocess.run([browser] + flags + ["--screenshot=" + shot, "--window-size=1280,1600",
                                            url], capture_output=True, timeout=120)
        check("browser screenshot written", os.path.isfile(shot))
        if os.path.isfile(shot):
            from PIL import Image
            with Image.open(shot) as im:
                lo, hi = im.convert("L").getextrema()
                check("screenshot is not blank (grey levels %d..%d)" % (lo, hi), hi - lo > 100)
        # The DOM after the browser loaded the page: one image per figure.
        dom = subprocess.run([browser] + flags + ["--dump-dom", url], capture_output=True,
                             text=True, timeout=120).stdout
        check("browser sees every figure: %d images" % dom.count("<img"),
              dom.count("<img") == len(figures) + 1)

    # Bad input: not a results folder.
    code, out = run("plot", tmp)
    check("plot of a non-results folder exits 2: %d %s" % (code, out), code == 2)

    # A Monte Carlo study: its figures, the comparison figure and its section in the report.
    text = open(os.path.join(src, "scenarios", "robust-case1.toml")).read()
    text = text.replace('horizon_s = 20.0                        # "0-20 s" [s]', "horizon_s = 3.0")
    robust = os.path.join(tmp, "robust.toml")
    open(robust, "w").write(text)
    study = os.path.join(root, "robustness", "mc")
    code, out = run("montecarlo", robust, "--samples", "4", "--out", study, "--quiet")
    check("montecarlo exit 0: " + out, code == 0)
    code, out = run("plot", study, "--compare", os.path.join(root, "robustness", "comparison"))
    check("plot of a study exit 0: " + out, code == 0)
    for stem in ("mc_distributions", "mc_sensitivity"):
        png = os.path.join(study, "figures", stem + ".png")
        check(stem + ".png exists", os.path.isfile(png))
        if os.path.isfile(png):
            width = struct.unpack(">I", open(png, "rb").read(24)[16:20])[0]
            check(stem + ".png is 1400 px wide, got %d" % width, width == 1400)
        check(stem + ".svg exists", os.path.isfile(os.path.join(study, "figures", stem + ".svg")))
    check("comparison figure written",
          os.path.isfile(os.path.join(root, "robustness", "comparison.png")) and
          os.path.isfile(os.path.join(root, "robustness", "comparison.svg")))
    code, out = run("report", root)
    check("report with a study exit 0: " + out, code == 0)
    page = open(os.path.join(root, "report.html")).read()
    mc = json.load(open(os.path.join(study, "montecarlo.json")))
    check("report has the Monte Carlo section", "Monte Carlo studies" in page)
    check("report names the study", "robustness/mc" in page and mc["study"]["scenario"] in page)
    worst = mc["controllers"]["srise"]["metrics"]["max_abs_error_m"]["worst_sample"]
    check("report gives the worst sample", "#%d" % worst in page)
    check("report inlines the study's figures and the comparison",
          page.count("data:image/png;base64,") == len(figures) + 1 + 3)
    code, out = run("plot", "--compare", os.path.join(tmp, "c"), run_dir)
    check("--compare without a study exits 2: %d %s" % (code, out), code == 2)

    # No sideways scroll at 1 280 px: a copy of the page (its figures are inline) with a script
    # that writes the layout's widths into the DOM, which headless Chromium dumps after load.
    if browser:
        probe = os.path.join(root, "report-width-probe.html")
        script = ("<script>window.addEventListener('load', function () {"
                  "var p = document.createElement('pre'); p.id = 'hyservo-width';"
                  "p.textContent = document.documentElement.scrollWidth + ' ' + window.innerWidth;"
                  "document.body.appendChild(p); });</script>")
        open(probe, "w").write(page.replace("</body>", script + "</body>"))
        dom = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                              "--hide-scrollbars", "--window-size=1280,1600",
                              "--virtual-time-budget=5000", "--dump-dom", "file://" + probe],
                             capture_output=True, text=True, timeout=120).stdout
        os.remove(probe)
        m = re.search(r'id="hyservo-width">(\d+) (\d+)<', dom)
        check("the report's layout widths were read", m is not None)
        if m:
            scroll, inner = int(m.group(1)), int(m.group(2))
            print("report at 1280 px: scrollWidth %d, innerWidth %d" % (scroll, inner))
            check("no sideways scroll at 1280 px: scrollWidth %d <= innerWidth %d" % (scroll, inner),
                  inner == 1280 and scroll <= inner)

    # Every controller on every run and study: the table ./run.sh writes and the report shows,
    # its numbers those of summary.json and montecarlo.json.
    check("report has the controllers table", "Every controller on every run and study" in page)
    compare = [sys.executable, os.path.join(src, "tools", "hyservo_compare.py")]
    md = os.path.join(tmp, "controllers.md")
    p = subprocess.run(compare + [root, "--markdown", md, "--json", md + ".json"],
                       capture_output=True, text=True)
    check("hyservo_compare exit 0: " + p.stderr, p.returncode == 0)
    table = json.load(open(md + ".json"))
    labels = [r[0] for r in table["rows"]]
    check("one row per controller, in the registry's order",
          labels == [summary["schema"]["controllers"][n]["label"] for n in
                     sorted(summary["controllers"],
                            key=lambda n: summary["schema"]["controllers"][n]["order"])])
    col = table["header"].index("small max\\|z1\\| mm")
    row = labels.index("SRISE")
    check("run column is summary.json's max |z1| in mm",
          table["rows"][row][col] == "%.4g" % (summary["controllers"]["srise"]["max_abs_error_m"] * 1e3))
    col = table["header"].index("robustness/mc mean")
    mean = mc["controllers"]["srise"]["metrics"]["max_abs_error_m"]["mean"]
    check("study column is montecarlo.json's mean", table["rows"][row][col] == "%.4g" % (mean * 1e3))
    check("markdown written", open(md).read().startswith("| controller |"))
    p = subprocess.run(compare + [tmp + "/nothing-here"], capture_output=True, text=True)
    check("hyservo_compare on a missing folder exits 2", p.returncode == 2)

    # The studies' steps of a benchmark (tests/data/benchmark-studies.toml: the shipped suite's
    # study steps, shortened), drawn by scripts/benchmark-figures.sh as ./run.sh draws them: the
    # saturation and unmodeled-dynamics sections of the report, and the Monte Carlo comparison.
    studies = os.path.join(root, "studies-benchmark")
    code, out = run("benchmark", os.path.join(src, "tests", "data", "benchmark-studies.toml"),
                    "--out", studies, "--quiet")
    check("studies benchmark exit 0: " + out, code == 0)
    p = subprocess.run(["bash", os.path.join(src, "scripts", "benchmark-figures.sh"), hyservo,
                        studies, root], capture_output=True, text=True)
    check("benchmark-figures.sh exit 0: " + p.stdout + p.stderr, p.returncode == 0)
    drawn = ["saturation/sweep.png", "saturation/sweep.svg", "saturation/sweep.md",
             "saturation/windup.md", "unmodeled-dynamics/sweeps.md", "robustness/comparison.png"]
    drawn += ["unmodeled-dynamics/%s_sweep.%s" % (s, e) for s in ("spool", "coulomb", "area_ratio")
              for e in ("png", "svg", "pdf")]
    drawn += [os.path.join(os.path.relpath(studies, root), "steps", s, "figures",
                           "mc_distributions.png") for s in ("robust-shipped", "robust-tuned")]
    for f in drawn:
        check(f + " drawn", os.path.isfile(os.path.join(root, f)))
    md_rows = lambda f: [l for l in open(os.path.join(root, f)) if l.startswith("| ")][1:]
    if p.returncode == 0:
        # 2 scenarios x 3 initial errors x 3 controllers; 2 x 3 x (RISE, RISE-AW); 3 controllers
        check("sweep.md: a row per scenario, error and controller",
              len(md_rows("saturation/sweep.md")) == 18)
        check("windup.md: a row per scenario, error and RISE variant",
              len(md_rows("saturation/windup.md")) == 12)
        check("sweeps.md: a row per controller", len(md_rows("unmodeled-dynamics/sweeps.md")) == 3)
    code, out = run("report", root)
    check("report with the studies exit 0: " + out, code == 0)
    page = open(os.path.join(root, "report.html")).read()

    def section(anchor):
        start = page.find("<h2 id='%s'>" % anchor)
        end = page.find("<h2", start + 1)
        return page[start:end if end >= 0 else len(page)] if start >= 0 else ""
    saturation, unmodeled = section("saturation"), section("unmodeled")
    check("report has the saturation section, in its contents",
          saturation != "" and "href='#saturation'" in page)
    check("saturation section: the sweep's figure and both tables",
          saturation.count("data:image/png;base64,") == 1 and saturation.count("<table>") == 2)
    check("saturation section: windup.md's numbers",
          all(l.split("|")[4].strip() in saturation for l in md_rows("saturation/windup.md")))
    check("report has the unmodeled-dynamics section, in its contents",
          unmodeled != "" and "href='#unmodeled'" in page)
    check("unmodeled-dynamics section: three figures and the table",
          unmodeled.count("data:image/png;base64,") == 3 and unmodeled.count("<table>") == 1)
    check("report's Monte Carlo section has the benchmark's studies",
          "studies-benchmark/steps/robust-tuned" in section("montecarlo"))

    # Foreign or broken folders: one line naming the file, exit 2, never a traceback.
    bad = os.path.join(tmp, "bad")
    os.makedirs(os.path.join(bad, "short"))
    shutil.copy(os.path.join(run_dir, "summary.json"), os.path.join(bad, "short"))
    lines = open(os.path.join(run_dir, "srise.csv")).read().splitlines()
    open(os.path.join(bad, "short", "srise.csv"), "w").write("\n".join(lines[:3] + ["0.5,1"]) + "\n")
    code, out = run("plot", os.path.join(bad, "short"))
    check("plot of a short CSV row: exit 2 naming file and line: %d %s" % (code, out),
          code == 2 and "srise.csv:4: 2 values, expected 12" in out and "Traceback" not in out)
    os.makedirs(os.path.join(bad, "empty"))
    open(os.path.join(bad, "empty", "summary.json"), "w").write("")
    code, out = run("report", bad)
    check("report on an empty summary.json: exit 2 naming it: %d %s" % (code, out),
          code == 2 and "empty/summary.json: not readable as JSON" in out and "Traceback" not in out)
    open(os.path.join(bad, "empty", "summary.json"), "w").write('{"controllers": {"srise": 5}}')
    code, out = run("report", bad)
    check("report on a summary of the wrong shape: exit 2, one line: %d %s" % (code, out),
          code == 2 and "Traceback" not in out and len(out.strip().splitlines()) == 1)
    code, out = run("plot", os.path.join(bad, "missing"))
    check("plot of a missing folder: exit 2", code == 2 and "no summary.json" in out)

# The decimation keeps every bin's extremes.
sys.path.insert(0, os.path.join(src, "tools"))
spec = importlib.util.spec_from_file_location("hr", os.path.join(src, "tools", "hyservo_results.py"))
hr = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hr)
np = hr.np
t = np.arange(100000) * 2e-4
y = np.sin(t)
y[12345] = 50.0
y[67890] = -40.0
td, yd = hr.minmax_decimate(t, y, bins=500)
check("decimated to at most 1000 points", len(td) <= 1000)
check("spike kept", 50.0 in yd and -40.0 in yd)
check("time order kept", bool(np.all(np.diff(td) >= 0)))

print("%d passed, %d failed" % (passed, failed))
sys.exit(1 if failed else 0)
