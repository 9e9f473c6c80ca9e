"""A closed-loop run's result as Python users handle results: numpy arrays by signal name, the
names python-control's TimeResponseData uses (time, outputs, inputs and their labels), a pandas
DataFrame, a numpy structured array (as FMPy's results) and a figure."""
import json

import numpy as np

from . import _hyservo

# The panels of Result.plot(): (title, signals, y label).
_PANELS = (("position", ("x1d_m", "x1_m"), "m"), ("tracking error", ("z1_m",), "m"),
           ("input", ("u_cmd_V", "u_V"), "V"))


class Result:
    """One closed-loop run: r.time_s and r[signal] are numpy arrays (r.signals the names, as the
    CSV's columns), r.metrics the metrics under summary.json's names, r.summary the controller's
    whole summary.json entry (gains, bounds, metrics), r.completed and r.failure.

    As python-control's time responses: r.time (= time_s), r.outputs (the position x1_m, the
    output y of the loop), r.inputs (the applied input u_V), r.output_labels and
    r.input_labels; r["time"] is time_s as in FMPy's results. r.to_pandas(), r.to_records() and
    r.plot() give the whole run as a DataFrame, a structured array and a figure."""

    output_labels = ["x1_m"]
    input_labels = ["u_V"]

    def __init__(self, raw):
        self.controller = raw["controller"]
        self.plant_model = raw["plant_model"]
        self.signals = list(raw["names"])
        self._data = raw["data"]
        self._data.setflags(write=False)
        self._index = {n: i for i, n in enumerate(self.signals)}
        self.summary = json.loads(raw["summary"])
        self.metrics = {m: self.summary[m] for m in _hyservo.metric_names()}
        self.completed = raw["completed"]
        self.failure = raw["failure"] or None

    @property
    def time_s(self):
        return self["time_s"]

    time = time_s

    @property
    def outputs(self):
        """The loop's output y = x1 [m] at each sample."""
        return self["x1_m"]

    @property
    def inputs(self):
        """The input applied to the valve, u after the limit [V], at each sample."""
        return self["u_V"]

    def __getitem__(self, signal):
        if signal == "time":
            signal = "time_s"
        if signal not in self._index:
            raise KeyError("no signal '%s' in this run (signals: %s)" %
                           (signal, ", ".join(self.signals)))
        return self._data[:, self._index[signal]]

    def __contains__(self, signal):
        return signal in self._index

    def __len__(self):
        return self._data.shape[0]

    def to_records(self):
        """The run as a numpy structured array, one field per signal (r.to_records()["z1_m"])."""
        out = np.empty(len(self), dtype=[(n, np.float64) for n in self.signals])
        for i, n in enumerate(self.signals):
            out[n] = self._data[:, i]
        return out

    def to_pandas(self):
        """The run as a pandas DataFrame, a column per signal (time_s first), as the CSV holds it.
        Needs pandas (Debian: python3-pandas)."""
        try:
            import pandas
        except ImportError as e:
            raise ImportError("Result.to_pandas needs pandas (apt-get install python3-pandas); "
                              "Result.to_records() gives a numpy structured array without "
                              "it") from e
        return pandas.DataFrame(self._data.copy(), columns=self.signals)

    def plot(self, axes=None):
        """Position and reference, tracking error, and commanded and applied input against time,
        in three panels of one figure (matplotlib), or into the three `axes` given; returns the
        axes. Signals the run does not record are left out."""
        import matplotlib.pyplot as plt
        if axes is None:
            _, axes = plt.subplots(len(_PANELS), 1, sharex=True, figsize=(7, 6),
                                   constrained_layout=True)
        if len(axes) != len(_PANELS):
            raise ValueError("Result.plot: expected %d axes, got %d" % (len(_PANELS), len(axes)))
        for ax, (title, signals, unit) in zip(axes, _PANELS):
            for s in signals:
                if s in self:
                    ax.plot(self.time_s, self[s], label=s)
            ax.set_title("%s: %s" % (self.controller, title))
            ax.set_ylabel(unit)
            ax.legend(loc="best")
            ax.grid(True, alpha=0.3)
        axes[-1].set_xlabel("time [s]")
        return axes

    def __repr__(self):
        return "<hyservo.Result %s: %d samples, max|z1| = %.4g m%s>" % (
            self.controller, self._data.shape[0], self.metrics["max_abs_error_m"],
            "" if self.completed else ", FAILED: " + self.failure)
