#!/usr/bin/env python3
"""Compare the summary.json files of two results trees: every controller's metrics must be
bitwise equal; fields present in only one tree are listed. Exit 1 on any metric difference.

    scripts/compare-summaries.py BEFORE_ROOT AFTER_ROOT
"""
import json
import os
import sys


def leaves(x, prefix=""):
    if isinstance(x, dict):
        for k, v in x.items():
            yield from leaves(v, prefix + "." + k if prefix else k)
    else:
        yield prefix, x


def main(before, after):
    diffs = 0
    names = sorted(d for d in os.listdir(before) if os.path.exists(os.path.join(before, d, "summary.json")))
    for name in names:
        a = json.load(open(os.path.join(before, name, "summary.json")))
        path_b = os.path.join(after, name, "summary.json")
        if not os.path.exists(path_b):
            print("%s: missing after" % name)
            diffs += 1
            continue
        b = json.load(open(path_b))
        metrics = [m["name"] for m in b.get("schema", {}).get("metrics", [])]
        for c, ca in a["controllers"].items():
            cb = b["controllers"].get(c)
            if cb is None:
                print("%s/%s: controller missing after" % (name, c))
                diffs += 1
                continue
            for m in metrics:
                if m in ca and ca[m] != cb.get(m):
                    print("%s/%s/%s: %r -> %r" % (name, c, m, ca[m], cb.get(m)))
                    diffs += 1
        la, lb = dict(leaves(a)), dict(leaves(b))
        added = sorted(k for k in lb if k not in la)
        removed = sorted(k for k in la if k not in lb)
        changed = sorted(k for k in la if k in lb and la[k] != lb[k])
        print("%s: metrics identical=%s; %d fields added, %d removed, %d other values changed" %
              (name, diffs == 0, len(added), len(removed), len(changed)))
        for k in removed:
            print("  removed: " + k)
        for k in changed:
            print("  changed: %s: %r -> %r" % (k, la[k], lb[k]))
        if added:
            tops = sorted({k.split(".")[0] if not k.startswith("controllers.") else ".".join(k.split(".")[:3]) for k in added})
            print("  added under: " + ", ".join(tops))
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
