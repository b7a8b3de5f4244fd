"""The whole control chain of Fig. 20 as one value: sensor, estimator, coils."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..errors import ParameterError
from .actuator import Actuator, CoilModel
from .sensor import EstimatorDelay, SensorModel, VelocityEstimator

__all__ = ["DigitalChain"]


@dataclass(frozen=True)
class DigitalChain:
    """Sensor, velocity estimator and actuation of the digital loop.

    ``actuator = "coil"`` drives each coil through its hysteresis current
    controller; ``"ideal"`` makes the currents equal their references at
    once (the actuation of the ideal analysis, kept for comparisons).
    ``eps`` (m/s) is the dead-zone width; ``None`` chooses it as
    ``eps_sigmas`` standard deviations of the estimator's noise at rest.
    """

    sensor: SensorModel
    estimator: VelocityEstimator
    coil: CoilModel
    actuator: Actuator = "coil"
    eps: float | None = None
    eps_sigmas: float = 3.0

    def __post_init__(self) -> None:
        if self.actuator not in ("coil", "ideal"):
            raise ParameterError(f"actuator = {self.actuator!r}: expected 'coil' or 'ideal'")
        if self.estimator.sample_period != self.sensor.sample_period:
            raise ParameterError("the estimator and the sensor need the same sample period")
        if self.eps is not None and not (math.isfinite(self.eps) and self.eps >= 0):
            raise ParameterError(f"eps = {self.eps:g} m/s: expected a finite number >= 0")
        if not (math.isfinite(self.eps_sigmas) and self.eps_sigmas >= 0):
            raise ParameterError(
                f"sensor.eps_sigmas = {self.eps_sigmas:g}: expected a finite number >= 0")

    @classmethod
    def from_params(cls, params, *, actuator: Actuator = "coil",
                    eps: float | None = None) -> DigitalChain:
        """The chain a parameter set declares; ``control.eps > 0`` counts as given."""
        if eps is None and params["control.eps"] > 0:
            eps = params["control.eps"]
        return cls(SensorModel.from_params(params), VelocityEstimator.from_params(params),
                   CoilModel.from_params(params), actuator, eps,
                   params["sensor.eps_sigmas"])

    @classmethod
    def ideal(cls, sample_period: float, params=None) -> DigitalChain:
        """Noise-free, lag-free sensor, plain difference, ideal actuation, no dead zone.

        As ``sample_period`` shrinks this loop tends to the ideal continuous one.
        """
        coil = CoilModel.from_params(params) if params is not None else CoilModel()
        return cls(SensorModel.ideal(sample_period), VelocityEstimator(sample_period, 0),
                   coil, "ideal", 0.0)

    @property
    def sample_period(self) -> float:
        return self.sensor.sample_period

    def with_sample_period(self, ts: float) -> DigitalChain:
        return replace(self, sensor=replace(self.sensor, sample_period=ts),
                       estimator=replace(self.estimator, sample_period=ts))

    def velocity_noise(self) -> float:
        return self.estimator.velocity_noise(self.sensor)

    def dead_zone(self) -> float:
        """The dead-zone width used: ``eps`` or ``eps_sigmas`` x the estimator noise."""
        if self.eps is not None:
            return self.eps
        return self.eps_sigmas * self.velocity_noise()

    def estimator_delay(self, params) -> EstimatorDelay:
        """Phase delay of the velocity estimator at the plant's natural frequency."""
        fn = math.sqrt(params["plant.k"] / params["plant.m"]) / (2 * math.pi)
        return self.estimator.delay_at(fn)

    def iref_max(self, imax: float) -> float:
        """Largest current reference: the coil's peak stays within ``imax``."""
        return imax if self.actuator == "ideal" else imax - self.coil.outer_band
