"""Result and Table as Python users handle results: python-control's names, FMPy's r["time"],
a structured array, pandas DataFrames and a figure, each holding the run's own numbers."""
import os

import matplotlib
import numpy as np
import pytest

import hyservo

matplotlib.use("Agg")
ROBUST = os.path.join(os.environ["HYSERVO_SOURCE_DIR"], "scenarios", "robust-case1.toml")


@pytest.fixture(scope="module")
def run():
    return hyservo.simulate(hyservo.default_scenario({"simulation.horizon_s": 0.5}), "srise")


def test_time_response_names(run):
    assert np.array_equal(run.time, run.time_s) and np.array_equal(run["time"], run["time_s"])
    assert np.array_equal(run.outputs, run["x1_m"]) and np.array_equal(run.inputs, run["u_V"])
    assert run.output_labels == ["x1_m"] and run.input_labels == ["u_V"]
    assert len(run) == run.time.size == 2501


def test_records_and_pandas_hold_the_same_numbers(run):
    rec = run.to_records()
    assert list(rec.dtype.names) == run.signals
    pandas = pytest.importorskip("pandas")
    df = run.to_pandas()
    assert isinstance(df, pandas.DataFrame) and list(df.columns) == run.signals
    for s in run.signals:
        assert np.array_equal(rec[s], run[s]) and np.array_equal(df[s].to_numpy(), run[s]), s
    df.loc[0, "x1_m"] = 1.0  # a copy: the result's own arrays are not changed
    assert run["x1_m"][0] != 1.0


def test_plot_draws_each_panel(run):
    axes = run.plot()
    assert len(axes) == 3
    lines = axes[0].get_lines()
    assert [ln.get_label() for ln in lines] == ["x1d_m", "x1_m"]
    assert np.array_equal(lines[1].get_ydata(), run["x1_m"])
    with pytest.raises(ValueError, match="expected 3 axes"):
        run.plot(axes=axes[:2])


def test_tables_to_pandas():
    pytest.importorskip("pandas")
    mc = hyservo.montecarlo(hyservo.load_scenario(ROBUST, {"simulation.horizon_s": 0.5}),
                            samples=2, seed=1, controllers=["pid"])
    df = mc.samples.to_pandas()
    assert list(df.columns) == mc.samples.columns and len(df) == len(mc.samples)
    for c in mc.samples.columns:
        if not isinstance(mc.samples[c], list):
            assert np.array_equal(df[c].to_numpy(), mc.samples[c], equal_nan=True), c
