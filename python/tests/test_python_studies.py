"""Python controllers in batch and Monte Carlo studies: each run its own instance of the class,
the same numbers as the same law in C++ (the plugin example), whatever the thread count; a
controller's exception raised; the class registered only for the call."""
import os

import numpy as np
import pytest

import hyservo

SRC = os.environ["HYSERVO_SOURCE_DIR"]
EXAMPLE = os.path.join(SRC, "examples", "custom-controller", "example.toml")
METRICS = ("max_abs_error_m", "rms_error_m", "max_abs_u_V")


@pytest.fixture(scope="module")
def scenario():
    hyservo.load_plugin(os.environ["HYSERVO_EXAMPLE_PLUGIN"])
    return hyservo.load_scenario(EXAMPLE, {"simulation.horizon_s": 2})


def pd_class(s):
    theta2, kp, kd = s.theta_nominal[1], s["controllers.example_pd.kp"], s[
        "controllers.example_pd.kd"]

    class StudyPd(hyservo.Controller):
        """The plugin example's law (examples/custom-controller/example_pd.cpp)."""
        name = "study_pd"
        instances = 0

        def __init__(self):
            StudyPd.instances += 1
            self.steps = 0

        def step(self, y, ref):
            self.steps += 1
            return theta2 * ref.v_m_per_s + kp * (ref.x_m - y.x1_m) + kd * (
                ref.v_m_per_s - y.x2_m_per_s)

    return StudyPd


def close(a, b):
    for m in METRICS:
        assert np.all(np.abs(a[m] - b[m]) <= 1e-12 * np.abs(b[m])), m


def test_montecarlo_of_a_python_controller_equals_the_cpp_law(scenario):
    cls = pd_class(scenario)
    cpp = hyservo.montecarlo(scenario, samples=6, seed=2, controllers=["example_pd"])
    py = hyservo.montecarlo(scenario, samples=6, seed=2, controllers=[cls], threads=2)
    assert py.samples["controller"] == ["study_pd"] * 6 and cls.instances >= 6
    close(py.samples, cpp.samples)
    one_thread = hyservo.montecarlo(scenario, samples=6, seed=2, controllers=[cls], threads=1)
    for c in py.samples.columns:
        if isinstance(py.samples[c], list):
            assert py.samples[c] == one_thread.samples[c], c
        else:
            assert np.array_equal(py.samples[c], one_thread.samples[c], equal_nan=True), c
    assert "study_pd" not in [c["name"] for c in hyservo.controllers()]


def test_batch_of_a_python_controller_beside_cpp_ones(scenario):
    cls = pd_class(scenario)
    # (a grid over the reference, not the plant: with no [nominal], the plant is the C++
    # controller's nominal model too, and this class keeps the base scenario's)
    t = hyservo.batch(scenario, {"trajectory.amplitude_m": [0.01, 0.02]},
                      controllers=["example_pd", cls])
    assert t["controller"] == ["example_pd", "study_pd"] * 2
    cpp = {m: t[m][0::2] for m in METRICS}
    py = {m: t[m][1::2] for m in METRICS}
    close(py, cpp)


def test_study_errors(scenario):
    class Raises(hyservo.Controller):
        name = "raises"

        def step(self, y, ref):
            raise ZeroDivisionError("from the study's controller")

    with pytest.raises(ZeroDivisionError, match="from the study's controller"):
        hyservo.montecarlo(scenario, samples=2, controllers=[Raises], threads=2)
    assert "raises" not in [c["name"] for c in hyservo.controllers()]
    with pytest.raises(TypeError, match="give the class Raises, not an instance"):
        hyservo.batch(scenario, {"plant.mass_kg": [24]}, controllers=[Raises()])
    with pytest.raises(TypeError, match="not a int"):
        hyservo.montecarlo(scenario, samples=2, controllers=[3])

    class Clash(hyservo.Controller):
        name = "srise"

    with pytest.raises(ValueError, match="registered C\\+\\+ controller"):
        hyservo.montecarlo(scenario, samples=2, controllers=[Clash])


def vector_pd_class(s):
    theta2, kp, kd = s.theta_nominal[1], s["controllers.example_pd.kp"], s[
        "controllers.example_pd.kd"]

    class VectorPd(hyservo.VectorController):
        """The plugin example's law for a group of runs, with numpy."""
        name = "vector_pd"
        groups = []

        def reset(self, n):
            VectorPd.groups.append(n)

        def step(self, y, ref):
            return theta2 * ref.v_m_per_s + kp * (ref.x_m - y.x1_m) + kd * (
                ref.v_m_per_s - y.x2_m_per_s)

    return VectorPd


def test_a_vectorised_controller_equals_the_cpp_law_in_a_study(scenario):
    cls = vector_pd_class(scenario)
    cpp = hyservo.montecarlo(scenario, samples=10, seed=4, controllers=["example_pd"])
    vec = hyservo.montecarlo(scenario, samples=10, seed=4, controllers=["srise", cls], threads=2)
    assert cls.groups == [10]  # one group of every sample (VECTOR_SAMPLES_TOGETHER)
    assert vec.samples["controller"] == ["srise", "vector_pd"] * 10
    close({m: vec.samples[m][1::2] for m in METRICS}, cpp.samples)
    cls.groups.clear()
    small = hyservo.montecarlo(scenario, samples=10, seed=4, controllers=["srise", cls],
                               samples_together=4)
    assert cls.groups == [4, 4, 2]
    for c in small.samples.columns:
        if not isinstance(small.samples[c], list):
            assert np.array_equal(small.samples[c], vec.samples[c], equal_nan=True), c
    # In a batch each run is stepped alone: a group of one.
    t = hyservo.batch(scenario, {"trajectory.amplitude_m": [0.02]}, controllers=["example_pd", cls])
    close({m: t[m][1:] for m in METRICS}, {m: t[m][:1] for m in METRICS})


def test_vectorised_controller_errors(scenario):
    class Short(hyservo.VectorController):
        name = "short"

        def step(self, y, ref):
            return np.zeros(1)

    with pytest.raises(ValueError, match="must return one number per run \\(3 here\\)"):
        hyservo.montecarlo(scenario, samples=3, controllers=[Short])

    class Raises(hyservo.VectorController):
        name = "raises_vector"

        def reset(self, n):
            raise KeyError("from reset")

    with pytest.raises(KeyError, match="from reset"):
        hyservo.montecarlo(scenario, samples=3, controllers=[Raises])
    assert "short" not in [c["name"] for c in hyservo.controllers()]
    with pytest.raises(ValueError, match="samples_together must be >= 1"):
        hyservo.montecarlo(scenario, samples=3, controllers=["example_pd"], samples_together=0)


def gains_pd_class(s, vector=False):
    theta2 = s.theta_nominal[1]

    class GainsPd(hyservo.VectorController if vector else hyservo.Controller):
        """The plugin example's law with its gains declared (settable and tunable)."""
        name = "gains_pd"
        gains = {"kp": s["controllers.example_pd.kp"], "kd": s["controllers.example_pd.kd"]}

        def step(self, y, ref):
            g = self.gains
            return theta2 * ref.v_m_per_s + g["kp"] * (ref.x_m - y.x1_m) + g["kd"] * (
                ref.v_m_per_s - y.x2_m_per_s)

    return GainsPd


def test_a_python_controllers_gains_come_from_the_scenario(scenario):
    for vector in (False, True):
        cls = gains_pd_class(scenario, vector)
        # Each run's instance gets its variant's gains (a vector class: a group of one per run).
        py = hyservo.batch(scenario, {"controllers.gains_pd.kp": [100.0, 220.0]}, controllers=[cls])
        cpp = hyservo.batch(scenario, {"controllers.example_pd.kp": [100.0, 220.0]},
                            controllers=["example_pd"])
        close(py, cpp)
        assert py["max_abs_error_m"][0] != py["max_abs_error_m"][1]
        # Without a table of its own, the class's defaults: the C++ law's gains of example.toml.
        mc = hyservo.montecarlo(scenario, samples=4, seed=3, controllers=[cls], threads=2)
        close(mc.samples, hyservo.montecarlo(scenario, samples=4, seed=3,
                                             controllers=["example_pd"]).samples)
    assert "gains_pd" not in [c["name"] for c in hyservo.controllers()]


def test_tune_a_python_controller_as_its_cpp_law(scenario):
    cls = gains_pd_class(scenario)
    cpp = hyservo.tune(scenario, "example_pd", samples=2, max_evaluations=12, threads=2)
    py = hyservo.tune(scenario, cls, samples=2, max_evaluations=12, threads=2)
    # kd, at zero, is not searched (a log scale), as in C++
    assert py.found_feasible and py.scenario is None and set(py.gains) == set(cpp.gains) == {"kp"}
    assert py.gains["kp"] != cls.gains["kp"]
    assert py.gains["kp"] == pytest.approx(cpp.gains["kp"], rel=1e-9)
    assert py.summary["after"]["objective_mm"] == pytest.approx(
        cpp.summary["after"]["objective_mm"], rel=1e-9)
    assert py.summary["optimizer"]["evaluations"] == cpp.summary["optimizer"]["evaluations"]
    vec = hyservo.tune(scenario, gains_pd_class(scenario, vector=True), samples=2,
                       max_evaluations=12, threads=2)
    assert vec.gains == py.gains  # the tuning set's runs stepped as one group

    class Tuned(cls):
        gains = dict(cls.gains, **py.gains)

    mc = hyservo.montecarlo(scenario, samples=3, seed=5, controllers=[Tuned])
    ref = hyservo.montecarlo(scenario.with_overrides({"controllers.example_pd.kp": py.gains["kp"]}),
                             samples=3, seed=5, controllers=["example_pd"])
    close(mc.samples, ref.samples)
    assert "gains_pd" not in [c["name"] for c in hyservo.controllers()]


def test_python_gains_errors(scenario):
    with pytest.raises(TypeError, match="declares no gains to tune"):
        hyservo.tune(scenario, pd_class(scenario))

    class Negative(hyservo.Controller):
        name = "negative"
        gains = {"kp": -1.0}

    with pytest.raises(ValueError, match=r"'negative': gains\['kp'\] = -1.0: expected a finite "
                                         r"number >= 0"):
        hyservo.montecarlo(scenario, samples=2, controllers=[Negative])

    class Listed(hyservo.Controller):
        name = "listed"
        gains = ["kp"]

    with pytest.raises(ValueError, match="gains must be a dict"):
        hyservo.tune(scenario, Listed)

    class BadName(hyservo.Controller):
        name = "bad_name"
        gains = {"k p": 1.0}

    with pytest.raises(ValueError, match="key 'k p': expected a name of letters"):
        hyservo.montecarlo(scenario, samples=2, controllers=[BadName])
    assert not {"negative", "listed", "bad_name"} & {c["name"] for c in hyservo.controllers()}
