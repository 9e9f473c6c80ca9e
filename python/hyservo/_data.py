"""Where the files shipped with hyservo are: the scenarios, the figure tools and the command-line
tool, in each way the package is installed.

- a wheel (pip install .): inside the package, hyservo/share/hyservo/ and hyservo/bin/hyservo;
- `cmake --install` or the Debian package: the package in PREFIX/lib/python3.X/dist-packages/,
  the files in PREFIX/share/hyservo/ and PREFIX/bin/hyservo;
- the build tree: links to the source tree's scenarios and tools beside the package.
"""
import os
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent


def _roots():
    """The package's folder and its parents up to an installation prefix, nearest first."""
    yield _PACKAGE
    yield from list(_PACKAGE.parents)[:4]


def _find(env, relative, wanted):
    """The path the environment variable `env` names, else the first root/`relative` that is
    `wanted`, else None."""
    given = os.environ.get(env)
    if given:
        return Path(given)
    for root in _roots():
        if wanted(root / relative):
            return root / relative
    return None


def data_dir():
    """The folder that holds the shipped `scenarios` and `tools` (share/hyservo), or None."""
    return _find("HYSERVO_DATA_DIR", "share/hyservo", lambda d: (d / "scenarios").is_dir())


def cli_path():
    """The command-line tool installed with this package, or None."""
    return _find("HYSERVO_BIN", "bin/hyservo",
                 lambda exe: exe.is_file() and os.access(exe, os.X_OK))


def shipped_scenarios():
    """The names of the shipped scenarios (consistent-case1, robust-case1, ...), sorted."""
    d = data_dir()
    if d is None:
        return []
    return sorted(p.stem for p in (d / "scenarios").glob("*.toml"))


def scenario_path(name):
    """The path of the shipped scenario `name` (with or without .toml); a FileNotFoundError that
    lists the shipped ones otherwise."""
    d = data_dir()
    stem = name[:-5] if name.endswith(".toml") else name
    if d is not None and (d / "scenarios" / (stem + ".toml")).is_file():
        return d / "scenarios" / (stem + ".toml")
    where = "no shipped scenarios were found" if d is None else "shipped: " + ", ".join(
        shipped_scenarios())
    raise FileNotFoundError("no shipped scenario '%s' (%s)" % (stem, where))
