#!/usr/bin/env python3
"""Reading hyservo's result files for the figures and the report: summary.json and the CSVs of a
run, montecarlo.json and samples.csv of a study, and the controllers' labels, colours and line
styles and the metrics' labels from the files' own `schema` block (written from the registry and
the metric table: a controller of a plugin gets its own label and style with no edit here).
Needs numpy (a dependency of python3-matplotlib).
"""

import csv
import json
import os
import signal
import sys

import numpy as np

# The figures of a run, in the report's order.
FIGURES = ["trajectory", "disturbance", "input", "error", "zoom"]
STYLES = {}
METRICS = []
# matplotlib dash patterns of the registry's line styles ("-..": dash-dot-dot).
DASHES = {"-": "-", "--": (0, (5, 2)), ":": (0, (1, 1)), "-.": (0, (6, 2, 1.5, 2)),
          "-..": (0, (6, 2, 1.5, 2, 1.5, 2))}


def learn_schema(doc):
    schema = doc.get("schema", {})
    for name, st in schema.get("controllers", {}).items():
        STYLES[name] = {"label": st["label"], "color": st["color"],
                        "ls": DASHES.get(st["line_style"], st["line_style"]),
                        "order": st.get("order", 1000)}
    if schema.get("metrics") and not METRICS:
        METRICS.extend(schema["metrics"])


def die(message, code=1):
    sys.stderr.write("hyservo: " + message + "\n")
    sys.exit(code)


class Stopped(BaseException):
    """SIGINT or SIGTERM, raised where the tool is (stop_on_signals()); `signum` says which."""

    def __init__(self, signum):
        super().__init__(signum)
        self.signum = signum


def stop_on_signals():
    """SIGINT and SIGTERM raise Stopped; a second signal, while the first one unwinds, is ignored
    (a terminal's Ctrl-C reaches both hyservo and this tool, and hyservo passes a SIGTERM on)."""
    def stop(signum, _frame):
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        raise Stopped(signum)
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)


def write_atomically(path, write):
    """Calls write(temporary path) and then moves the temporary into place by one rename: `path`
    is either its earlier content or the whole new one, never half a file, whatever stops the
    tool (the temporary, ".NAME.tmpPID" beside it, is removed)."""
    folder, name = os.path.split(os.path.abspath(path))
    tmp = os.path.join(folder, ".%s.tmp%d" % (name, os.getpid()))
    try:
        write(tmp)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def read_json(path):
    """A JSON file hyservo wrote; a broken one ends the command with one line naming it (exit 2)."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        die("%s: not readable as JSON (%s)" % (path, e), 2)
    except RecursionError:  # Python's decoder recurses: nesting past its limit
        die("%s: not readable as JSON (nested deeper than Python's JSON reader goes)" % path, 2)


MAX_LINE_BYTES = 1 << 20  # a run's rows are well under 1 kB; a sparse or binary file has no line


def _lines(f, path):
    """The file's lines, each at most MAX_LINE_BYTES (a longer one ends the command, naming it)."""
    number = 0
    while True:
        line = f.readline(MAX_LINE_BYTES + 1)
        if not line:
            return
        number += 1
        if len(line) > MAX_LINE_BYTES:
            die("%s:%d: a line longer than 1 MiB (not a CSV file hyservo wrote)" % (path, number), 2)
        yield line


def read_csv(path):
    """A run's CSV as columns; a row of the wrong length, a cell that is not a number or a line
    past 1 MiB ends the command with one line naming the file and the line (exit 2)."""
    rows = []
    with open(path, newline="", errors="replace") as f:
        reader = csv.reader(_lines(f, path))
        try:
            header = next(reader, None)
            if not header:
                die("%s: empty (no header)" % path, 2)
            for row in reader:
                if not row:
                    continue
                line = reader.line_num
                if len(row) != len(header):
                    die("%s:%d: %d values, expected %d (one per column)" % (
                        path, line, len(row), len(header)), 2)
                try:
                    rows.append([float(x) for x in row])
                except ValueError as e:
                    die("%s:%d: %s" % (path, line, e), 2)
        except csv.Error as e:
            die("%s:%d: %s" % (path, reader.line_num, e), 2)
    data = np.array(rows) if rows else np.zeros((0, len(header)))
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


def load_run(run_dir, with_series=True):
    """(summary, {controller: columns of its CSV} (empty unless with_series), check or None)."""
    summary_path = os.path.join(run_dir, "summary.json")
    if not os.path.isfile(summary_path):
        die("%s: no summary.json (not a hyservo results folder)" % run_dir, 2)
    summary = read_json(summary_path)
    learn_schema(summary)
    series = {}
    for name in summary.get("controllers", {}) if with_series else []:
        path = os.path.join(run_dir, name + ".csv")
        if os.path.isfile(path):
            series[name] = read_csv(path)
    check = None
    check_path = os.path.join(run_dir, "check.json")
    if os.path.isfile(check_path):
        check = read_json(check_path)
    return summary, series, check


def style(name):
    return STYLES.get(name, {"label": name, "color": "#555555", "ls": ":", "order": 1000})


def ordered(names):
    """SRISE first, then RISE, then any other controller."""
    return sorted(names, key=lambda n: (style(n)["order"], n))


def load_study(study_dir):
    study = read_json(os.path.join(study_dir, "montecarlo.json"))
    learn_schema(study)
    rows = {}
    with open(os.path.join(study_dir, "samples.csv"), newline="") as f:
        for r in csv.DictReader(f):
            rows.setdefault(r["controller"], []).append(r)
    return study, rows


def column(rows, name, scale=1.0):
    return np.array([float(r[name]) * scale for r in rows if r[name] != "" and r["completed"] == "1"])
