"""Helpers shared by the tests (importable because pytest puts ``tests/`` on the path)."""

from __future__ import annotations

from functools import cache
from typing import Any

import numpy as np

import emva

#: Tight integrator settings for the closed-form tests that ask more than the
#: defaults give (DP5 loses energy proportionally to rtol: 5.6e-6 relative
#: over 1,000 periods at rtol = 1e-9, 3.7e-5 at the default 1e-8).
TIGHT = emva.SimulationOptions(rtol=1e-13, atol_x=1e-16, atol_v=1e-13)

#: Accurate settings for sequences that the defaults (rtol = 1e-8) only give to ~1e-7.
ACCURATE = emva.SimulationOptions(rtol=1e-11, atol_x=1e-14, atol_v=1e-11)


@cache
def preset() -> emva.Params:
    """The shipped default parameter set (validated once)."""
    return emva.load_params(preset="dibernardo2012")


def variant(**changes: Any) -> emva.Params:
    """The preset with ``section__key=value`` changes, e.g. ``friction__Fc=3``."""
    return preset().replace({k.replace("__", "."): v for k, v in changes.items()})


def frictionless(**changes: Any) -> emva.Params:
    """The preset without any friction (Fc = Fs = b = 0), plus ``changes``."""
    return variant(**{"friction__Fc": 0.0, "friction__Fs": 0.0, "friction__b": 0.0, **changes})


def energy(params: emva.Params, x: Any, v: Any) -> np.ndarray:
    """Mechanical energy, eq. (9)."""
    x = np.asarray(x, dtype=float)
    v = np.asarray(v, dtype=float)
    return 0.5 * params["plant.m"] * v**2 + 0.5 * params["plant.k"] * (x - params.x0) ** 2


def omega(params: emva.Params) -> float:
    """Natural angular frequency sqrt(k/m)."""
    return float(np.sqrt(params["plant.k"] / params["plant.m"]))


KICK_T = 0.03  # s: the bounce pulse holds the armature on the open stop this long


def bounce_law() -> emva.KeyOnLaw:
    """No feedback; a 30 ms pulse asking 1 kN, i.e. the full coil force F(Imax, xM - x)."""
    return emva.KeyOnLaw(K=0.0, law="none", kickoff=emva.Kickoff(KICK_T, 1000.0, "open"),
                         saturate=True)


#: the simulators every closed-form, event-location and property test runs through:
#: the ideal loop and the virtual bench with the ideal chain (no noise, lag or coils)
SIMULATORS = ("ideal", "bench")
BENCH_TS = 1e-4  # s: the bench's sample period in those tests


def run(simulator: str, params: emva.Params, control: emva.KeyOnLaw, *,
        options: emva.SimulationOptions | None = None, ts: float = BENCH_TS, **kwargs: Any):
    """``emva.simulate`` or ``simulate_digital`` with ``DigitalChain.ideal(ts, params)``,
    with the same integrator settings (the bench's own defaults when none are given)."""
    if simulator == "ideal":
        return emva.simulate(params, control, options=options, **kwargs)
    from dataclasses import fields

    from emva.digital import DigitalChain, simulate_digital
    from emva.digital.loop import DigitalOptions

    bench_options = (DigitalOptions() if options is None else DigitalOptions(
        **{f.name: getattr(options, f.name) for f in fields(options)}))
    return simulate_digital(params, control, chain=DigitalChain.ideal(ts, params),
                            options=bench_options, **kwargs)
