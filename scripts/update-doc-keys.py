#!/usr/bin/env python3
"""Rewrite docs/scenarios.md's generated key tables from `hyservo keys` (tests/test_docs.cpp
checks that they agree).

    scripts/update-doc-keys.py [BIN]      (default build/release/hyservo)
"""
import os
import re
import subprocess
import sys

root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
binary = sys.argv[1] if len(sys.argv) > 1 else os.path.join(root, "build", "release", "hyservo")
keys = subprocess.run([binary, "keys"], capture_output=True, text=True, check=True).stdout
tables = {m.group(1): m.group(2).rstrip("\n") + "\n"
          for m in re.finditer(r"^\[([^\]]+)\]\n(.*?)(?=^\[|\Z)", keys, re.S | re.M)}
path = os.path.join(root, "docs", "scenarios.md")
doc = open(path).read()


def replace(m):
    name = m.group(2)
    if name not in tables:
        sys.exit("docs/scenarios.md has a block for [%s], which `hyservo keys` does not print" % name)
    return m.group(1) + tables[name] + m.group(4)


doc = re.sub(r"(<!-- keys:([^:]+):[^\n]*\n)(.*?)(<!-- /keys -->)", replace, doc, flags=re.S)
missing = [n for n in tables if "<!-- keys:%s:" % n not in doc]
open(path, "w").write(doc)
if missing:
    sys.exit("docs/scenarios.md has no block for: " + ", ".join(missing))
