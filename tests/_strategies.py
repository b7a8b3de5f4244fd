"""Hypothesis strategies: random valid parameter sets and initial states."""

from __future__ import annotations

from typing import Any

from hypothesis import strategies as st

import emva


def _f(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


@st.composite
def raw_params(draw: st.DrawFn) -> dict[str, dict[str, Any]]:
    """A nested dict that :func:`emva.params.validate` accepts (SI units).

    Ranges are those of a valve actuator (millimetre strokes, tens of newtons)
    but wide: mass 0.02-2 kg, stiffness 1e3-1e6 N/m, friction up to 30 N.
    """
    xm = draw(_f(2e-3, 2e-2))
    x_min = xm * draw(_f(0.01, 0.45))
    x_max = xm * (1.0 - draw(_f(0.01, 0.45)))
    fc = draw(_f(0.0, 15.0))
    fs = fc + draw(_f(0.0, 15.0))
    imax = draw(_f(1.0, 30.0))
    return {
        "plant": {"m": draw(_f(0.02, 2.0)), "k": draw(_f(1e3, 1e6)), "xM": xm,
                  "x_min": x_min, "x_max": x_max},
        "friction": {"Fc": fc, "Fs": fs, "vs": draw(_f(1e-3, 1.0)),
                     "delta": draw(st.sampled_from([1.0, 0.5, 2.0]) | _f(0.3, 3.0)),
                     "b": draw(st.sampled_from([0.0]) | _f(0.0, 50.0))},
        "impact": {"r": draw(st.sampled_from([0.0, 1.0]) | _f(0.0, 1.0))},
        "magnet": {"law": "inverse_square", "a": draw(_f(1e-7, 1e-5)),
                   "g0": draw(_f(1e-4, 3e-3)), "Imax": imax},
        "control": {"K": draw(_f(0.0, 40.0)), "catch_current": imax},
        "target": {"x_open": x_max - 0.1 * (x_max - x_min),
                   "x_closed": x_min + 0.1 * (x_max - x_min),
                   "rx": 0.05 * (x_max - x_min)},
    }


@st.composite
def valid_params(draw: st.DrawFn) -> emva.Params:
    return emva.params.validate(draw(raw_params()))


@st.composite
def initial_state(draw: st.DrawFn, params: emva.Params) -> tuple[float, float]:
    """A position in the stroke (stops included) and a velocity of at most 2 m/s."""
    lo, hi = params["plant.x_min"], params["plant.x_max"]
    x = draw(st.sampled_from([lo, hi, params.x0]) | st.floats(lo, hi))
    v = draw(st.sampled_from([0.0]) | _f(-2.0, 2.0))
    return x, v
