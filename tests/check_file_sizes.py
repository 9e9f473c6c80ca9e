#!/usr/bin/env python3
"""The size rule (ctest file_sizes): no source file of the project over 400 lines. A file that
grows past it wants splitting by what its parts do (docs/architecture.md); the function-size rule
(80 lines) is clang-tidy's readability-function-size in .clang-tidy.

    tests/check_file_sizes.py [SOURCE_DIR]
"""
import pathlib
import sys

LIMIT = 400
ROOTS = ["include", "src", "apps", "python", "tests", "bench", "examples", "scripts", "cmake"]
SUFFIXES = {".hpp", ".h", ".cpp", ".c", ".py", ".sh", ".cmake"}


def sources(src):
    for root in ROOTS:
        for path in sorted((src / root).rglob("*")):
            if path.is_file() and (path.suffix in SUFFIXES or path.name == "CMakeLists.txt"):
                yield path
    yield src / "CMakeLists.txt"


def main():
    src = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".").resolve()
    checked, over = 0, []
    for path in sources(src):
        with open(path, "rb") as f:
            lines = sum(1 for _ in f)
        checked += 1
        if lines > LIMIT:
            over.append((lines, path.relative_to(src).as_posix()))
    for lines, name in sorted(over, reverse=True):
        print(f"FAIL: {name}: {lines} lines, over the limit of {LIMIT}")
    if not over:
        print(f"file_sizes: {checked} files, none over {LIMIT} lines")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
