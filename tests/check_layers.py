#!/usr/bin/env python3
"""The layering check (ctest layers): every library, tool and binding file belongs to one part of
tests/layers.toml, no file includes from a part listed after its own (except a source file where
an [[upward]] entry allows it, and the known breaks listed there), no known break is listed that
no longer occurs, and the project's headers include each other without a loop.

    tests/check_layers.py [SOURCE_DIR]
"""
import pathlib
import re
import sys
import tomllib

ROOTS = ["include", "src", "apps", "python/src"]
SUFFIXES = {".hpp", ".h", ".cpp", ".c"}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)


def part_of(path, parts):
    """The part whose longest entry matches `path` (a file, or a folder ending in /)."""
    best, length = None, -1
    for name, entries in parts.items():
        for e in entries:
            hit = path.startswith(e) if e.endswith("/") else path == e
            if hit and len(e) > length:
                best, length = name, len(e)
    return best


def resolve(src, including, name):
    """The repository path an #include "name" in `including` reaches, or None (a system file)."""
    for base in [pathlib.Path(including).parent, pathlib.Path("include"), pathlib.Path("src")]:
        candidate = base / name
        if (src / candidate).is_file():
            return candidate.as_posix()
    return None


def includes(src):
    edges = {}
    for root in ROOTS:
        for f in sorted((src / root).rglob("*")):
            if f.suffix not in SUFFIXES or not f.is_file():
                continue
            rel = f.relative_to(src).as_posix()
            text = f.read_text(encoding="utf-8", errors="replace")
            targets = [resolve(src, rel, n) for n in INCLUDE.findall(text)]
            edges[rel] = sorted({t for t in targets if t is not None})
    return edges


def header_loops(edges):
    """Every loop among headers, each once (as the path from its first header back to it)."""
    loops, state = [], {}

    def visit(node, stack):
        state[node] = "open"
        stack.append(node)
        for nxt in edges.get(node, []):
            if not nxt.endswith((".hpp", ".h")):
                continue
            if state.get(nxt) == "open":
                loops.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = "done"

    for node in sorted(edges):
        if node.endswith((".hpp", ".h")) and node not in state:
            visit(node, [])
    return loops


def main():
    src = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    rules = tomllib.loads((src / "tests/layers.toml").read_text(encoding="utf-8"))
    parts = rules["parts"]
    rank = {name: i for i, name in enumerate(parts)}
    known = set(rules.get("known", {}).get("breaks", []))
    upward = {(r["from"], r["to"]): r["why"] for r in rules.get("upward", [])}
    for a, b in upward:
        for p in (a, b):
            if p not in parts:
                print(f"FAIL: tests/layers.toml: [[upward]] names part '{p}', which is not in [parts]")
                return 1
    edges = includes(src)
    problems, seen_known = [], set()
    for f in edges:
        if part_of(f, parts) is None:
            problems.append(f"{f}: in no part of tests/layers.toml (add it to the part it belongs to)")
    for f, targets in edges.items():
        pf = part_of(f, parts)
        for t in targets:
            pt = part_of(t, parts)
            if pf is None or pt is None or rank[pt] <= rank[pf]:
                continue
            if (pf, pt) in upward and not f.endswith((".hpp", ".h")):
                continue
            key = f"{f} -> {t}"
            if key in known:
                seen_known.add(key)
                continue
            problems.append(f"{key}: {pf} includes {pt}, a layer above it (tests/layers.toml)")
    for key in sorted(known - seen_known):
        problems.append(f"tests/layers.toml lists '{key}' as a known break, which no longer occurs: "
                        "take it out")
    for loop in header_loops(edges):
        problems.append("headers include each other in a loop: " + " -> ".join(loop))
    for p in problems:
        print("FAIL:", p)
    if not problems:
        print(f"layers: {len(edges)} files in {len(parts)} parts, each including only its own and "
              f"lower parts ({len(upward)} upward allowance, {len(known)} known breaks), "
              "no header loop")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
