"""Compiled pieces of the key-on strategies that are not the paper's law (private).

The contract, in numbered rules (the public objects are in
:mod:`emva.strategies.laws`):

1. The resonance excitation is an open-loop square force of amplitude
   ``amp`` (its sign is the direction of the first half wave), frequency
   ``freq`` (Hz), duty ``duty`` in ``(0, 1]`` and phase ``phase`` in
   ``[0, 1)`` (a fraction of the period). Within one period, at the position
   ``p = frac(t freq + phase)``: ``+amp`` on ``[0, duty / 2)``, ``0`` on
   ``[duty / 2, 1 / 2)``, ``-amp`` on ``[1 / 2, (1 + duty) / 2)``, ``0``
   up to ``1``. With ``duty = 1`` the two coils take turns every half period.
2. A switching instant belongs to the segment it starts: both functions read
   the position a fixed ``1e-9`` of a period late, so a simulator that ends
   a step exactly on :func:`square_wave_next_switch` sees the new value
   there, and the next switch strictly later.
3. ``freq <= 0`` means no wave: the force is 0 and there is no switch.
"""

import math

import numba as nb

_LATE = 1e-9  # of a period: rule 2


@nb.njit(cache=True)
def square_wave(t, amp, freq, duty, phase):
    """The square force at ``t`` (rules 1-3)."""
    if freq <= 0.0:
        return 0.0
    q = t * freq + phase + _LATE
    p = q - math.floor(q)
    if p < 0.5 * duty:
        return amp
    if 0.5 <= p < 0.5 + 0.5 * duty:
        return -amp
    return 0.0


@nb.njit(cache=True)
def square_wave_next_switch(t, freq, duty, phase):
    """The first switching instant strictly after ``t`` (inf without a wave)."""
    if freq <= 0.0:
        return math.inf
    q = t * freq + phase + _LATE
    base = math.floor(q)
    p = q - base
    b = 1.0
    if p < 0.5 * duty:
        b = 0.5 * duty
    elif p < 0.5:
        b = 0.5
    elif p < 0.5 + 0.5 * duty:
        b = 0.5 + 0.5 * duty
    return (base + b - phase) / freq
