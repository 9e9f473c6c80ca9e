"""The loop's frequency response from Python (docs/analysis.md): hyservo.frequency_response."""
import json

from . import _hyservo
from . import _scenario


class FrequencyResponse:
    """The loop's frequency response (docs/analysis.md), broken at the valve input: f_Hz and the
    complex arrays P (x1/u), L (-c/u), S (u/w), T (-c/w) measured on the simulation, L_model the
    closed form of the linearised loop at the same frequencies (NaN where the controller offers
    no linearisation), the per-frequency distortion, transient and peak_u_V, `margins` and
    `model_margins` (dicts: gain_margin_dB, phase_margin_deg, their crossovers, bandwidth_Hz,
    peak_sensitivity; None where a margin does not exist) and `summary` (freqresp.json's entry)."""

    def __init__(self, raw):
        for key in ("f_Hz", "P", "L", "S", "T", "L_model", "distortion", "transient", "peak_u_V"):
            raw[key].setflags(write=False)
            setattr(self, key, raw[key])
        doc = json.loads(raw["json"])
        (self.controller, self.summary), = doc["controllers"].items()
        self.margins = self.summary["measured"]
        self.model_margins = self.summary["model"]
        self.completed = self.summary["completed"]
        self.failure = self.summary.get("failure")

    def __repr__(self):
        m = self.margins
        return "<hyservo.FrequencyResponse %s: %d frequencies, GM %s dB, PM %s deg>" % (
            self.controller, len(self.f_Hz), m["gain_margin_dB"], m["phase_margin_deg"])


def frequency_response(scenario, controller, amplitude_V=0.01, from_Hz=1.0, to_Hz=None,
                       per_decade=10, settle_s=5.0, window_s=1.0, refine=True):
    """Measures the loop of `controller` (a registered name, or a Controller instance) on the
    scenario's true plant by a stepped sine of `amplitude_V` at the valve input, as `hyservo
    freqresp` does, beside the closed form where the controller offers one. to_Hz defaults to
    min(1000, 0.45 / simulation.period_s). Returns a FrequencyResponse."""
    o = _hyservo.FrequencyResponseOptions()
    o.amplitude_V = float(amplitude_V)
    o.from_Hz = float(from_Hz)
    period = float(_scenario(scenario, "frequency_response")["simulation.period_s"])
    o.to_Hz = float(to_Hz) if to_Hz is not None else min(1000.0, 0.45 / period)
    o.per_decade = int(per_decade)
    o.settle_s = float(settle_s)
    o.window_s = float(window_s)
    o.refine_margins = bool(refine)
    return FrequencyResponse(_hyservo.freqresp(_scenario(scenario, "frequency_response")._parsed,
                                               controller, o))
