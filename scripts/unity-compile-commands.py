#!/usr/bin/env python3
"""A compile database with one entry per source file, from a unity build's.

A unity build's compile_commands.json (CMake's UNITY_BUILD) lists its batches,
unity_N_cxx.cxx, each of which #includes some of a target's files; a tool that reads the
database per file (clang-tidy) needs each file's own command. Each file gets its batch's
command with the batch's path replaced by the file's; every other entry is kept as it is.

    scripts/unity-compile-commands.py BUILD_DIR OUT_DIR   # writes OUT_DIR/compile_commands.json
"""
import json
import re
import sys
from pathlib import Path

INCLUDE = re.compile(r'^#include "(.+)"$')


def per_file(entries):
    out = []
    for e in entries:
        batch = e["file"]
        if "/Unity/unity_" not in batch:
            out.append(e)
            continue
        for line in Path(batch).read_text().splitlines():
            m = INCLUDE.match(line.strip())
            if m:
                out.append(dict(e, file=m.group(1), command=e["command"].replace(batch, m.group(1))))
    return out


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__.strip().splitlines()[-1].strip())
    build, out = Path(sys.argv[1]), Path(sys.argv[2])
    entries = json.loads((build / "compile_commands.json").read_text())
    out.mkdir(parents=True, exist_ok=True)
    (out / "compile_commands.json").write_text(json.dumps(per_file(entries), indent=1) + "\n")


if __name__ == "__main__":
    main()
