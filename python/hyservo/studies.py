"""Batches and Monte Carlo studies from Python: hyservo.batch, montecarlo and merge, as the CLI's
batch, montecarlo and merge compute them."""
import contextlib
import csv
import io
import json
import math
import os

import numpy as np

from . import Controller, VectorController, _hyservo, _scenario, _toml_value

# Samples advanced together in a study with a VectorController (one Python call a period for
# each group): large enough that the call's cost is shared by many runs.
VECTOR_SAMPLES_TOGETHER = 128


@contextlib.contextmanager
def _registered_controllers(controllers, what):
    """(the controller names, the classes) for a call, with each hyservo.Controller or
    VectorController subclass among `controllers` registered under its `name` for the call (each
    run gets an instance of its own); the first exception any of its instances raised is raised
    when the call returns."""
    if controllers is None:
        controllers = []
    elif isinstance(controllers, (str, type)):
        controllers = [controllers]
    names, classes = [], []
    for c in controllers:
        if isinstance(c, str):
            names.append(c)
        elif isinstance(c, type) and issubclass(c, (Controller, VectorController)):
            classes.append(c)
            names.append(c.name)
        elif isinstance(c, (Controller, VectorController)):
            raise TypeError("%s: give the class %s, not an instance: each run gets an instance of "
                            "its own" % (what, type(c).__name__))
        else:
            raise TypeError("%s: controllers are registered names such as 'srise' or "
                            "hyservo.Controller subclasses, not a %s" % (what, type(c).__name__))
    registered = []
    try:
        for cls in classes:
            registered.append(_hyservo.ControllerClass(cls, issubclass(cls, VectorController)))
        yield names, classes
        for r in registered:
            r.rethrow_if_failed()
    finally:
        for r in registered:
            r.close()


@contextlib.contextmanager
def _study_controllers(scenario, controllers, what):
    """(the scenario, the controller names, whether one is a VectorController) for a study: the
    controllers as _registered_controllers registers them, and an empty [controllers.<name>]
    table added for each class."""
    with _registered_controllers(controllers, what) as (names, classes):
        if classes:
            scenario = scenario.with_overrides({"controllers." + c.name: {} for c in classes})
        yield scenario, names, any(issubclass(c, VectorController) for c in classes)


class Table(dict):
    """Columns by name (numpy float arrays; text columns as lists of str), in the order of the
    CSV the CLI writes; t.columns lists them."""

    @classmethod
    def from_csv(cls, text):
        rows = list(csv.reader(io.StringIO(text)))
        t = cls()
        if not rows:
            return t
        header, body = rows[0], rows[1:]
        for i, name in enumerate(header):
            cells = [r[i] if i < len(r) else "" for r in body]
            try:
                t[name] = np.array([float(c) if c != "" else math.nan for c in cells])
            except ValueError:
                t[name] = cells
        return t

    @classmethod
    def from_columns(cls, columns):
        """[(name, values)] as the module gives them (the C++ table's columns)."""
        t = cls()
        for name, values in columns:
            t[name] = values
        return t

    @property
    def columns(self):
        return list(self.keys())

    def to_pandas(self):
        """The table as a pandas DataFrame, its columns in order (Debian: python3-pandas)."""
        try:
            import pandas
        except ImportError as e:
            raise ImportError("Table.to_pandas needs pandas (apt-get install "
                              "python3-pandas)") from e
        return pandas.DataFrame({c: self[c] for c in self.columns})

    def __len__(self):
        return len(next(iter(self.values()))) if dict.__len__(self) else 0

    def __repr__(self):
        return "<hyservo.Table %d rows: %s>" % (len(self), ", ".join(self.columns))


def _grid_axis(key, values):
    if isinstance(values, str):  # "V1,V2,..." or "START:STOP:COUNT", as `batch --grid`
        return key, list(_hyservo.parse_grid_axis(key + "=" + values))
    return key, [_toml_value(v) for v in values]


def batch(scenario, grid, controllers=None, threads=0):
    """Every combination of the grid's values ({dotted key: list of values, or the CLI's
    "START:STOP:COUNT" / "V1,V2" text}), each controller on each: what `hyservo batch --grid`
    computes, as a Table with the batch CSV's columns (the grid's keys, controller, every metric,
    completed, failure). A controller is a registered name or a hyservo.Controller subclass
    (each run its own instance, its calls holding the GIL: they take turns between threads)."""
    axes = [_grid_axis(k, v) for k, v in grid.items()]
    with _study_controllers(_scenario(scenario, "batch"), controllers, "batch") as (s, names, _):
        columns = _hyservo.batch(s._text, s._source, s._overrides, axes, names, int(threads))
    return Table.from_columns(columns)


def _write_new_file(path, text):
    """Writes `text` to a temporary beside `path` and links it there, which fails if anything is at
    `path` by then (FileExistsError): the file is whole or absent, whatever stops the write, and
    never replaces another."""
    folder, name = os.path.split(os.path.abspath(path))
    tmp = os.path.join(folder, ".%s.tmp%d" % (name, os.getpid()))
    try:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            f.write(text)
        try:
            os.link(tmp, path)
        except FileExistsError:
            raise FileExistsError("write: %s already exists (a study is never written over "
                                  "another)" % path) from None
    finally:
        if os.path.lexists(tmp):
            os.remove(tmp)


class MonteCarloResult:
    """A Monte Carlo study: .samples (a Table with samples.csv's columns), .summary
    (montecarlo.json as a dict; None for a shard) and .partial (the shard's partial result, what
    `hyservo merge` combines)."""

    def __init__(self, summary, samples, partial):
        self.summary = json.loads(summary) if summary else None
        self.samples = Table.from_columns(samples)
        self.partial = json.loads(partial)
        self._partial_text = partial
        self._summary_text = summary

    def write(self, folder):
        """Writes montecarlo.json and samples.csv into `folder` (made if missing), byte for byte
        what `hyservo montecarlo --out folder` writes for the same study; returns their paths.
        A shard has no montecarlo.json (ValueError: merge the shards first). Never replaces a
        file: FileExistsError names the one already there, and nothing is written."""
        if self.summary is None:
            raise ValueError("write: a shard's result has no montecarlo.json; hyservo.merge the "
                             "shards first")
        folder = os.fspath(folder)
        files = {"montecarlo.json": self._summary_text,
                 "samples.csv": _hyservo.samples_csv_of(self._partial_text)}
        paths = [os.path.join(folder, name) for name in files]
        for path in paths:
            if os.path.lexists(path):
                raise FileExistsError("write: %s already exists (a study is never written over "
                                      "another)" % path)
        os.makedirs(folder, exist_ok=True)
        for path, text in zip(paths, files.values()):
            _write_new_file(path, text)
        return paths

    def __repr__(self):
        return "<hyservo.MonteCarloResult %d rows%s>" % (
            len(self.samples), "" if self.summary else " (a shard)")


def montecarlo(scenario, samples=None, seed=None, threads=0, shard=None, controllers=None,
               samples_together=None):
    """The Monte Carlo study of `hyservo montecarlo`: `samples` draws (default: [uncertainty]
    samples) from the scenario's [uncertainty] with `seed` (default: its seed), every controller
    on each; shard "I/N" runs one part. Bitwise what the CLI computes for the same arguments,
    whatever `threads` and `samples_together` (samples advanced as one group: 8, or
    VECTOR_SAMPLES_TOGETHER with a VectorController). Controllers as in batch: names, or
    hyservo.Controller and hyservo.VectorController subclasses."""
    with _study_controllers(_scenario(scenario, "montecarlo"), controllers,
                            "montecarlo") as (s, names, vector):
        if samples_together is None and vector:
            samples_together = VECTOR_SAMPLES_TOGETHER
        texts = _hyservo.montecarlo(s._parsed, None if samples is None else int(samples),
                                    None if seed is None else int(seed), names, int(threads),
                                    shard or "",
                                    None if samples_together is None else int(samples_together))
    return MonteCarloResult(*texts)


def merge(partials, scenario=None):
    """`hyservo merge`: shards' partial results combined into the study one whole run gives
    (.summary and .samples bitwise the whole run's). Each partial is a shard's
    MonteCarloResult, its .partial dict, or the path of a partial-I-of-N.json. Checked as the CLI
    checks them: one study, no sample twice, none missing, and every draw re-derived from
    `scenario` (default: the scenario file the shards ran); a problem raises ValueError with the
    CLI's message."""
    items = []
    for i, p in enumerate(partials):
        if isinstance(p, MonteCarloResult):
            items.append((False, p._partial_text, "partial %d" % (i + 1)))
        elif isinstance(p, dict):
            items.append((False, json.dumps(p), "partial %d" % (i + 1)))
        elif isinstance(p, (str, bytes, os.PathLike)):
            path = os.fspath(p)
            items.append((True, path, path))
        else:
            raise TypeError("merge: partial %d is a %s; expected a MonteCarloResult, its .partial "
                            "dict or a partial-I-of-N.json path" % (i + 1, type(p).__name__))
    return MonteCarloResult(*_hyservo.merge(
        items, None if scenario is None else _scenario(scenario, "merge")._parsed))
