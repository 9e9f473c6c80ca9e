#!/usr/bin/env python3
"""RISE's integral windup in the saturation study (docs/saturation.md). For each saturation
scenario and initial error, RISE and RISE-AW were run with the valve limit as shipped and with it
lifted to 1000 V (the benchmark's steps windup-<scenario>-<e>mm-{shipped,free}, benchmarks/hyservo.toml).
The windup is what the integral of (24) accumulates because the valve is at its limit: the peak
|rise_integral_V| (rise_aw_integral_V) as shipped over the same peak with the limit lifted (1 = no windup), with the
integral's value at the end (5 s), which both runs settle to. Writes OUT/windup.md.

    saturation-windup.py BENCH OUT   (BENCH: the folder `hyservo benchmark` wrote)
"""
import csv
import os
import sys

SCENARIOS = ["saturation-initial-error", "saturation-low-usat"]
ERRORS_MM = [1, 5, 10]
CONTROLLERS = [("rise", "RISE"), ("rise_aw", "RISE-AW")]


def integral(path, column):
    with open(path) as f:
        values = [float(r[column]) for r in csv.DictReader(f)]
    return max(abs(v) for v in values), values[-1]


def main(bench, out):
    table = ["| scenario | initial error mm | controller | peak &#124;integral&#124; V, as shipped | "
             "the same, limit lifted | windup (ratio) | integral at 5 s V |",
             "|---|---|---|---|---|---|---|"]
    for s in SCENARIOS:
        for e in ERRORS_MM:
            for name, label in CONTROLLERS:
                base = os.path.join(bench, "steps", "windup-%s-%dmm-" % (s, e))
                peak, end = integral(base + "shipped/%s.csv" % name, name + "_integral_V")
                peak_free, _ = integral(base + "free/%s.csv" % name, name + "_integral_V")
                table.append("| %s | %d | %s | %.4g | %.4g | %.3g | %.4g |" % (
                    s, e, label, peak, peak_free, peak / peak_free, end))
    with open(os.path.join(out, "windup.md"), "w") as f:
        f.write("\n".join(table) + "\n")
    print("wrote %s/windup.md" % out)
    return 0


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip())
    os.makedirs(sys.argv[2], exist_ok=True)
    sys.exit(main(sys.argv[1], sys.argv[2]))
