#!/usr/bin/env python3
"""Every controller on every scenario and Monte Carlo study of a results tree, in one table.

    hyservo_compare.py ROOT [--markdown OUT.md] [--json OUT.json]

Reads ROOT/<scenario>/summary.json (a `hyservo run`) and ROOT/**/montecarlo.json (a `hyservo
montecarlo`), and writes, per controller (rows, in the registry's order), max |z1| of each run
and, for each study, the mean, p95 and worst max |z1| over its samples and the share of samples
whose command went beyond u_sat. `./run.sh` runs it on results/ (results/controllers.md);
`hyservo report` shows the same table. Only the Python standard library.
"""
import json
import os
import sys


def _load(path):
    """The JSON file at path; a broken one ends the command with one line naming it (exit 2)."""
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError, RecursionError) as e:
        why = "nested too deep" if isinstance(e, RecursionError) else str(e)
        print("hyservo: %s: not readable as JSON (%s)" % (path, why), file=sys.stderr)
        sys.exit(2)


def collect(root):
    """{'runs': [(name, summary)], 'studies': [(name, montecarlo)], 'controllers': [names],
    'labels': {name: label}} for the results tree at ROOT."""
    runs, studies = [], []
    for dirpath, _, files in sorted(os.walk(root)):
        rel = os.path.relpath(dirpath, root)
        if "summary.json" in files and rel != ".":
            runs.append((rel, _load(os.path.join(dirpath, "summary.json"))))
        if "montecarlo.json" in files and rel != ".":
            studies.append((rel, _load(os.path.join(dirpath, "montecarlo.json"))))
    # A study's own folder may hold a replayed run; only top-level runs are scenarios.
    runs = [(n, s) for n, s in runs if os.sep not in n]
    labels, order, names = {}, {}, set()
    for _, doc in runs + studies:
        for n, style in doc.get("schema", {}).get("controllers", {}).items():
            labels.setdefault(n, style.get("label", n))
            order.setdefault(n, style.get("order", 1000))
        names.update(doc["controllers"].keys())
    controllers = sorted(names, key=lambda n: (order.get(n, 1000), n))
    return {"runs": runs, "studies": studies, "controllers": controllers,
            "labels": {n: labels.get(n, n) for n in controllers}}


def _mm(v):
    return "-" if v is None else "%.4g" % (v * 1e3)


def table(data):
    """(header, rows): rows of strings, one per controller."""
    header = ["controller"]
    for name, _ in data["runs"]:
        header.append("%s max\\|z1\\| mm" % name)
    for name, _ in data["studies"]:
        header += ["%s mean" % name, "p95", "worst", "beyond u_sat"]
    rows = []
    for c in data["controllers"]:
        row = [data["labels"][c]]
        for _, s in data["runs"]:
            r = s["controllers"].get(c)
            if r is None:
                row.append("-")
            else:
                row.append(_mm(r["max_abs_error_m"]) + ("" if r["completed"] else " (failed)"))
        for _, mc in data["studies"]:
            st = mc["controllers"].get(c)
            if st is None:
                row += ["-"] * 4
                continue
            m = st["metrics"]["max_abs_error_m"]
            failed = len(st.get("failed_samples", []))
            row += [_mm(m["mean"]), _mm(m["p95"]), _mm(m["max"]),
                    "%.1f %%" % (100.0 * st["exceeded_u_sat_share"]) +
                    (" (%d failed)" % failed if failed else "")]
        rows.append(row)
    return header, rows


def markdown(data):
    header, rows = table(data)
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    notes = ["", "Runs: max |z1| over the run. Studies (n samples each): mean, p95 and worst of "
             "max |z1| over the samples [mm], and the share of samples whose command exceeded "
             "u_sat at least once."]
    for name, mc in data["studies"]:
        notes.append("- %s: %d samples, seed %s, scenario %s" %
                     (name, mc["study"]["samples"], mc["study"]["seed"],
                      mc["study"].get("scenario", "?")))
    return "\n".join(out + notes) + "\n"


def html_table(data, escape):
    header, rows = table(data)
    head = "".join("<th>%s</th>" % escape(h.replace("\\|", "|")) for h in header)
    body = "".join("<tr>%s</tr>" % "".join("<td>%s</td>" % escape(x) for x in r) for r in rows)
    return "<table><tr>%s</tr>%s</table>" % (head, body)


def main(argv):
    if not argv or argv[0].startswith("-"):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    root, out_md, out_json = argv[0], None, None
    i = 1
    while i < len(argv):
        if argv[i] in ("--markdown", "--json") and i + 1 < len(argv):
            if argv[i] == "--markdown":
                out_md = argv[i + 1]
            else:
                out_json = argv[i + 1]
            i += 2
        else:
            print("hyservo_compare.py: unknown argument '%s'" % argv[i], file=sys.stderr)
            return 2
    if not os.path.isdir(root):
        print("hyservo_compare.py: %s is not a folder" % root, file=sys.stderr)
        return 2
    data = collect(root)
    if not data["runs"] and not data["studies"]:
        print("hyservo_compare.py: %s holds no summary.json or montecarlo.json" % root,
              file=sys.stderr)
        return 2
    text = markdown(data)
    for path, content in ((out_md, text), (out_json, None)):
        if path is None:
            continue
        if content is None:
            header, rows = table(data)
            content = json.dumps({"header": header, "rows": rows}, indent=1) + "\n"
        tmp = path + ".tmp%d" % os.getpid()
        with open(tmp, "w") as f:
            f.write(content)
        os.replace(tmp, path)
    if out_md is None:
        sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
