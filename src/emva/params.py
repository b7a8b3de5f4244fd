"""Parameter sets: TOML files in SI units, presets, overrides and validation.

A parameter set has the sections below. Every key is documented in
``docs/parameters.md``; :data:`SCHEMA` is the single source of truth for
names, units, defaults and allowed ranges, and the documentation test checks
that the two agree.

Validation errors are :class:`~emva.errors.ParameterError` with a one-line
message naming the key and what is allowed.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import tomli_w

from .errors import ParameterError

__all__ = [
    "SCHEMA",
    "Key",
    "Params",
    "available_presets",
    "load_params",
    "parse_override",
    "recording_reads",
]

# Sections read while a recording is active (see :func:`recording_reads`).
_READS: ContextVar[set[str] | None] = ContextVar("emva_param_reads", default=None)


@contextmanager
def recording_reads() -> Iterator[set[str]]:
    """Collect the names of the parameter sections read inside the block.

    Every read through ``params["section.key"]`` or ``params.section`` of any
    parameter set (derived ones included) is recorded; a cache keyed by the
    sections a computation declares can so check the declaration.
    """
    reads: set[str] = set()
    token = _READS.set(reads)
    try:
        yield reads
    finally:
        _READS.reset(token)


@dataclass(frozen=True)
class Key:
    """One parameter: its unit, default (``None`` = required) and range."""

    name: str
    unit: str
    doc: str
    default: Any = None
    lo: float | None = None  # allowed range; open or closed per lo_open/hi_open
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    choices: tuple[Any, ...] | None = None
    kind: type = float
    required_if: tuple[str, str] | None = None  # (key, value): required only then
    hint: str = ""
    least_nonzero: float | None = None  # 0 (off) or at least this: (0, least) is refused

    def allowed(self) -> str:
        if self.choices is not None:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        if self.kind is str:
            return "a string"
        if self.least_nonzero is not None:
            return "0 or " + self._interval(self.least_nonzero, False)
        return self._interval(self.lo, self.lo_open)

    def _interval(self, lo: float | None, lo_open: bool) -> str:
        lo_text = "-inf" if lo is None else f"{lo:g}"
        hi = "inf" if self.hi is None else f"{self.hi:g}"
        left = "(" if (lo is None or lo_open) else "["
        right = ")" if (self.hi is None or self.hi_open) else "]"
        unit = "" if self.unit in ("", "-") else f" {self.unit}"
        return f"a finite number in {left}{lo_text}, {hi}{right}{unit}"


def _k(name: str, unit: str, doc: str, **kw: Any) -> Key:
    return Key(name, unit, doc, **kw)


_MM = "lengths are in metres: did you give millimetres?"

# Physical bounds that involve several keys (checked after the single-key ranges; the
# reasons are in the keys' docs)
RX_MIN_OF_STROKE = 1e-3  # target.rx / (x_max - x_min)
L_MIN = 1e-5  # H, coil inductance at the widest gap
SWITCH_RAMP_MIN = 1e-6  # s, 2 band L / V: the fastest crossing of the hysteresis band
# sample rate / filter_cutoff at most, by filter order: the direct-form coefficients of a
# Butterworth low-pass lose its poles near z = 1 to rounding (error about 1e-16 / w^n)
RATE_PER_CUTOFF_MAX = {3: 1e4, 4: 3e3, 5: 1e3, 6: 300.0}

SCHEMA: dict[str, tuple[Key, ...]] = {
    "meta": (
        _k("name", "", "Name of the valve or parameter set.", default="", kind=str),
        _k("description", "", "Free text.", default="", kind=str),
        _k("provenance", "", "Where the values come from.", default="", kind=str),
    ),
    "plant": (
        _k("m", "kg", "Moving mass (armature and valve). At least 1 g: the lightest "
           "armature and valve weigh tens of grams, and a lighter mass on the same spring "
           "swings in microseconds, below the time resolution of a run.", lo=1e-3, hi=100),
        _k("k", "N/m", "Total spring stiffness. At least 1 N/m: the springs of a valve "
           "actuator hold it at mid-stroke against gravity and friction.", lo=1.0, hi=1e9),
        _k("xM", "m", "Distance between the two cores; x0 = xM/2 is the spring rest position.",
           lo=0, hi=0.1, lo_open=True, hint=_MM),
        _k("x_min", "m", "Upper stop (valve closed): smallest gap to the upper core.",
           lo=0, hi=0.1, lo_open=True, hint=_MM),
        _k("x_max", "m", "Lower stop (valve open): largest gap to the upper core.",
           lo=0, hi=0.1, lo_open=True, hint=_MM),
    ),
    "friction": (
        _k("Fc", "N", "Coulomb (sliding) friction force.", lo=0, hi=1e4),
        _k("Fs", "N", "Static (breakaway) friction force; Fs >= Fc.", lo=0, hi=1e4),
        _k("vs", "m/s", "Stribeck velocity. At least 10 um/s: lubricated contacts "
           "measure 1e-4 to 1e-2 m/s, and a slower drop from Fs to Fc is a step that a run "
           "resolves only with nanosecond steps (the switch model already has Fs and Fc).",
           lo=1e-5, hi=100),
        _k("delta", "-", "Stribeck exponent (1 in the paper). At least 0.1: measured "
           "exponents lie between 0.5 and 2; below 0.1 the curve drops from Fs to about "
           "Fc + (Fs - Fc)/e at any speed, a step at v = 0 that turns the armature "
           "back and forth nanoseconds apart.", lo=0.1, hi=10),
        _k("b", "N s/m", "Viscous friction coefficient. At most 1000 N s/m: valve "
           "dampers and lubricant films measure at most hundreds of N s/m, and with "
           "m >= 1 g the viscous time m/b stays above 1 us (a stiffer damper, b/m near "
           "1e8 1/s, needs nanosecond steps and ends a run at max_steps).", lo=0, hi=1e3),
    ),
    "impact": (
        _k("r", "-", "Restitution coefficient at both stops: v+ = -r v-.", lo=0, hi=1),
    ),
    "magnet": (
        _k("law", "", "Force law of one magnet F(i, g): 'inverse_square' "
           "(F = a i^2 / (g + g0)^2) or 'table' (force map from a CSV file).",
           default="inverse_square", choices=("inverse_square", "table"), kind=str),
        _k("a", "N m^2/A^2", "Inverse-square law coefficient.", lo=0, hi=1, lo_open=True,
           required_if=("law", "inverse_square")),
        _k("g0", "m", "Inverse-square law gap offset (fringing, residual gap).", lo=0, hi=0.1,
           required_if=("law", "inverse_square"), hint=_MM),
        _k("table", "", "CSV force map with columns i (A), g (m), F (N) on a full grid; "
           "a relative path is taken from the parameter file's folder.",
           default="", kind=str, required_if=("law", "table")),
        _k("Imax", "A", "Largest current either coil can carry.", lo=0, hi=1000, lo_open=True),
    ),
    "control": (
        _k("K", "N", "Key-on control gain: u = K sgn(v).", default=22.0, lo=0, hi=1e4,
           hint="the gain is a force magnitude"),
        _k("law", "", "'paper' (u = K sgn v) or 'energy' (brakes when E > E*).",
           default="paper", choices=("paper", "energy"), kind=str),
        _k("eps", "m/s", "Dead-zone half width on the velocity (0 = ideal law).",
           default=0.0, lo=0, hi=10),
        _k("kickoff_time", "s", "Duration of each kick-off pulse (0 = no kick-off). "
           "Otherwise at least 1 us: a coil current rises in tens of microseconds or more, so a "
           "shorter pulse moves nothing, and a pulse of 1e-300 s ends where it starts (a step "
           "size underflow).", default=1.0e-3, lo=0, hi=1, least_nonzero=1e-6),
        _k("kickoff_force", "N", "Force requested during a kick-off pulse.",
           default=20.0, lo=0, hi=1e4),
        _k("kickoff_direction", "", "Direction of the first pulse.",
           default="open", choices=("open", "closed"), kind=str),
        _k("kickoff_pulses", "-", "1, or 2 (second pulse of opposite sign right after).",
           default=1, choices=(1, 2), kind=int),
        _k("catch_current", "A",
           "Feed-forward holding current of the catching coil (limited to Imax).",
           default=18.0, lo=0, hi=1000),
    ),
    "target": (
        _k("stop", "", "Stop the key-on drives the valve to.", default="open",
           choices=("open", "closed"), kind=str),
        _k("x_open", "m", "Centre of the target region at the open stop (Omega_o).",
           default=6.45e-3, lo=0, hi=0.1, lo_open=True, hint=_MM),
        _k("x_closed", "m", "Centre of the target region at the closed stop (Omega_c).",
           default=0.55e-3, lo=0, hi=0.1, lo_open=True, hint=_MM),
        _k("rx", "m", "Position radius of the target ellipse. At least 1/1000 of the stroke "
           "x_max - x_min: a position sensor over the stroke resolves about 1/4096 of it, so a "
           "narrower region is one the loop cannot tell it is in.", default=0.4e-3, lo=0,
           hi=0.1, lo_open=True, hint=_MM),
        _k("rv", "m/s", "Velocity radius of the target ellipse. At least 1 mm/s: valves seat "
           "at 0.01 to 0.5 m/s, and a speed estimated from position readings is not resolved "
           "to better than millimetres per second.", default=0.1, lo=1e-3, hi=100),
        _k("t_max", "s", "Largest admissible key-on time.", default=0.1, lo=0, hi=100,
           lo_open=True),
    ),
    "coil": (
        _k("R", "ohm", "Resistance of each coil. At least 1 mohm: a coil of tens to hundreds "
           "of copper turns has tenths of an ohm or more, and with R near 1e-300 ohm the "
           "closed-form relaxation of a resting coil towards V/R (1e300 A) rounds its "
           "current to 0.",
           default=0.5, lo=1e-3, hi=100),
        _k("L_leak", "H", "Gap-independent (leakage) part of the coil inductance "
           "L(g) = L_leak + L_c / (g + L_g0). L_leak and L_c together: the smallest "
           "inductance, at the widest gap of the stroke, is at least 10 uH (an actuator coil "
           "around an iron core has millihenries; with nanohenries the current follows the "
           "supply within nanoseconds and runs end at max_steps).", default=0.2e-3, lo=0,
           hi=10),
        _k("L_c", "H m", "Gap-dependent inductance coefficient (2 a of the inverse-square "
           "law would be the linear-magnetics value; see docs/digital.md). With L_leak: the "
           "inductance at the widest gap is at least 10 uH.", default=2.0e-6, lo=0, hi=1),
        _k("L_g0", "m", "Gap offset of the inductance law.", default=1.0e-3, lo=0, hi=0.1,
           hint=_MM),
        _k("V", "V", "Supply (battery) voltage of the coil drivers.", default=12.0, lo=0,
           hi=1000, lo_open=True),
        _k("band", "A", "Inner hysteresis band (half width): supply on below iref - band, "
           "freewheel above iref + band. Wide enough that the current, rising at most at V / L "
           "(L at the widest gap), takes at least 1 us to cross it (2 band L / V >= 1 us): a "
           "hysteresis driver's power switches toggle at tens to hundreds of kHz, and a "
           "narrower band switches every few nanoseconds (runs end at max_steps).",
           default=0.25, lo=0, hi=100, lo_open=True),
        _k("outer_band", "A", "Outer hysteresis band: reverse voltage above iref + outer_band "
           "(must exceed band, which bounds it from below).", default=0.5, lo=0, hi=100,
           lo_open=True),
    ),
    "sensor": (
        _k("sample_period", "s", "Period of the digital control task (zero-order hold). At "
           "least 1 us: engine control units run the task every 50 to 1000 us and a dedicated "
           "FPGA controller every few microseconds; every sample is an event of the run, so a "
           "nanosecond period ends at max_steps within milliseconds.", default=70e-6,
           lo=1e-6, hi=0.01),
        _k("bandwidth", "Hz", "First-order bandwidth of the position sensor "
           "(0 = ideal sensor, no lag).", default=37e3, lo=0, hi=1e9),
        _k("noise_std", "m", "Standard deviation of the Gaussian noise on each reading.",
           default=2.0e-6, lo=0, hi=1e-3, hint=_MM),
        _k("quantum", "m", "Quantisation step of the reading (0 = none); default "
           "10 mm / 4096, a 12-bit converter over the sensor range. Otherwise at least 1 nm, "
           "finer than any position sensor resolves: below about 1e-21 m a reading's count "
           "of steps overflows a 64-bit integer and every reading is wrong.",
           default=10e-3 / 4096, lo=0, hi=1e-3, hint=_MM, least_nonzero=1e-9),
        _k("range", "m", "Measuring range of the sensor, from 0; readings are clipped to it.",
           default=10e-3, lo=0, hi=1, lo_open=True, hint=_MM),
        _k("offset", "m", "Sensor reading minus x (mounting offset).", default=0.0,
           lo=-0.1, hi=0.1, hint=_MM),
        _k("seed", "-", "Seed of the measurement noise (same seed, same run).", default=0,
           kind=int),
        _k("filter_order", "-", "Order of the Butterworth low-pass of the velocity "
           "estimator (0 = plain backward difference).", default=2,
           choices=(0, 1, 2, 3, 4, 5, 6), kind=int),
        _k("filter_cutoff", "Hz", "Cut-off frequency of the velocity estimator's low-pass "
           "(below the Nyquist frequency). At least 1 Hz, below any valve's motion; and from "
           "the third order on, at least 1/10000 (order 3), 1/3000 (4), 1/1000 (5) or 1/300 "
           "(6) of the sample rate 1/sample_period: estimators sample 5 to 50 times faster "
           "than the cut-off, and a high-order Butterworth filter much slower than its "
           "samples is numerically unstable (order 6 at 1/3000 diverges; near 1e-300 Hz the "
           "design fails).", default=1000.0, lo=1.0, hi=1e6),
        _k("eps_sigmas", "-", "Dead-zone width in standard deviations of the estimated "
           "velocity's noise, used when no eps is given.", default=3.0, lo=0, hi=100),
    ),
    "strategies": (
        _k("resonance_force", "N", "Amplitude F_r of the open-loop resonance excitation "
           "(a square force, saturated at the coil bounds).", default=22.0, lo=0, hi=1e4,
           lo_open=True),
        _k("resonance_ratio", "-", "Drive frequency of the resonance excitation over the "
           "nominal natural frequency sqrt(k/m) / (2 pi).", default=1.0, lo=0, hi=10,
           lo_open=True),
        _k("resonance_duty", "-", "Fraction of each half period a coil of the resonance "
           "excitation is on (1 = the coils take turns without a pause).", default=1.0,
           lo=0, hi=1, lo_open=True),
        _k("resonance_phase", "-", "Phase of the resonance excitation at t = 0, as a "
           "fraction of its period.", default=0.0, lo=0, hi=1, hi_open=True),
        _k("bound_depth", "-", "Where the current-limit bound stops pumping: its energy "
           "target is that of rest this far inside Omega (in target radii rx).",
           default=0.25, lo=0, hi=1, lo_open=True),
        _k("mc_friction", "-", "Monte Carlo of the comparison: Fc, Fs, vs and b uniform "
           "within this fraction of their values.", default=0.2, lo=0, hi=1, hi_open=True),
        _k("mc_stiffness", "-", "Monte Carlo of the comparison: k uniform within this "
           "fraction.", default=0.05, lo=0, hi=1, hi_open=True),
        _k("mc_mass", "-", "Monte Carlo of the comparison: m uniform within this fraction.",
           default=0.05, lo=0, hi=1, hi_open=True),
    ),
    "landing": (
        _k("v_contact", "m/s", "Contact speed of the soft landing's reference profile.",
           default=0.012, lo=0, hi=10, lo_open=True),
        _k("slope", "1/s", "Slope of the reference speed against the distance to the stop "
           "(w_ref = v_contact + slope d).", default=300.0, lo=0, hi=1e5, lo_open=True),
        _k("gain", "1/s", "Tracking gain of the reference speed (error decay rate).",
           default=500.0, lo=0, hi=1e6, lo_open=True),
        _k("hold_margin", "-", "Holding force above the spring force at the stop, as a "
           "fraction (0.2 = 20 % more).", default=0.2, lo=0, hi=10),
        _k("v_plan", "m/s", "Bench: contact speed the planned approach aims at (the sampled, "
           "noisy loop lands within a few times this; keep it well below v_target).",
           default=0.05, lo=0, hi=1, lo_open=True),
        _k("contact_distance", "m", "Bench: measured distance to the stop taken as contact "
           "(0 = three standard deviations of a reading).", default=0.0, lo=0, hi=1e-3,
           hint=_MM),
        _k("delay_compensation", "-", "Bench: 1 predicts the estimate ahead by the "
           "estimator's delay, 0 uses it as it is.", default=1, choices=(0, 1), kind=int),
        _k("v_target", "m/s", "Contact speed a landing must not exceed to count as soft.",
           default=0.1, lo=0, hi=100, lo_open=True),
        _k("hold_window", "s", "Holding time simulated after the landing (holding power).",
           default=10e-3, lo=0, hi=10, lo_open=True),
    ),
}

_SECTION_DOCS = {
    "meta": "Description of the set (free text, optional).",
    "plant": "Spring-mass armature and its stroke.",
    "friction": "Stribeck friction, set-valued at rest.",
    "impact": "Impacts at the stops.",
    "magnet": "Force law of each magnet and the current limit.",
    "control": "Key-on controller (optional section; defaults shown).",
    "target": "Target regions and key-on time limit (optional section).",
    "coil": "Coil drivers of the digital loop (optional section; docs/digital.md).",
    "sensor": "Position sensor, sampling and velocity estimator of the digital loop "
              "(optional section; docs/digital.md).",
    "strategies": "Key-on strategies compared by emva strategies (optional section; "
                  "docs/strategies.md).",
    "landing": "Catch and soft landing after the key-on, and the holding that follows "
               "(optional section; docs/landing.md).",
}

# Sections a file must contain (the others have defaults for every key).
_REQUIRED_SECTIONS = ("plant", "friction", "impact", "magnet")


@dataclass(frozen=True)
class Params:
    """A validated parameter set (SI units).

    Read values as ``params["friction.Fs"]`` or ``params.friction["Fs"]``;
    derive variants with :meth:`replace`. Instances are immutable and
    hashable through :meth:`digest`, which keys caches.
    """

    values: Mapping[str, Mapping[str, Any]]
    source: str = field(default="<dict>", compare=False)  # where the values came from
    base_dir: str = field(default=".", compare=False)

    # -- access ---------------------------------------------------------
    def __getitem__(self, dotted: str) -> Any:
        section, _, key = dotted.partition(".")
        reads = _READS.get()
        if reads is not None:
            reads.add(section)
        try:
            return self.values[section][key]
        except KeyError:
            raise KeyError(dotted) from None

    def __getattr__(self, section: str) -> Mapping[str, Any]:
        if section.startswith("_") or section not in SCHEMA:
            raise AttributeError(section)
        reads = _READS.get()
        if reads is not None:
            reads.add(section)
        return self.values[section]

    @property
    def x0(self) -> float:
        """Spring rest position, the middle of the cores."""
        return 0.5 * self["plant.xM"]

    @property
    def target_center(self) -> float:
        stop = self["target.stop"]
        return self["target.x_open"] if stop == "open" else self["target.x_closed"]

    def replace(self, overrides: Mapping[str, Any]) -> Params:
        """A new validated set with ``{"section.key": value}`` changed."""
        changes = dict(overrides)
        raw = {s: dict(v) for s, v in self.values.items()}
        for dotted, value in changes.items():
            section, _, key = dotted.partition(".")
            if section not in SCHEMA or not key:
                raise ParameterError(
                    f"{_shown(dotted)}: unknown parameter (sections: {', '.join(SCHEMA)})")
            raw.setdefault(section, {})[key] = value
        # a key that is only required under another choice holds a placeholder that
        # need not pass its range (magnet.a = 0 with a force table): leave it out
        for section, keys in SCHEMA.items():
            for k in keys:
                if k.required_if is None or f"{section}.{k.name}" in changes:
                    continue
                ref, want = k.required_if
                placeholder = k.default if k.default is not None else 0.0
                if (raw.get(section, {}).get(ref) != want
                        and raw.get(section, {}).get(k.name) == placeholder):
                    raw[section].pop(k.name)
        return validate(raw, source=f"{self.source} with overrides", base_dir=self.base_dir)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        return {s: dict(v) for s, v in self.values.items()}

    def to_toml(self) -> str:
        return tomli_w.dumps(self.to_dict())

    def digest(self) -> str:
        """Stable hash of the values (not of the source path)."""
        import hashlib

        d = self.to_dict()
        d.pop("meta", None)
        if self["magnet.law"] == "table":
            d["magnet"]["table"] = _file_digest(self.table_path())
        return hashlib.sha256(tomli_w.dumps(d).encode()).hexdigest()[:16]

    def table_path(self) -> Path:
        p = Path(self["magnet.table"])
        return p if p.is_absolute() else Path(self.base_dir) / p

    def __hash__(self) -> int:
        return hash(self.digest())


def _file_digest(path: Path) -> str:
    import hashlib

    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    except OSError:
        return "missing"


def _shown(name: Any) -> str:
    """A user-given name for a one-line message: as it is, or quoted if unprintable."""
    text = str(name)
    return text if text.isprintable() else repr(text)


def _check_value(section: str, key: Key, value: Any) -> Any:
    dotted = f"{section}.{key.name}"
    if key.kind is str:
        if not isinstance(value, str):
            raise ParameterError(f"{dotted} = {value!r}: expected {key.allowed()}")
        if key.choices is not None and value not in key.choices:
            raise ParameterError(f"{dotted} = {value!r}: expected {key.allowed()}")
        return value
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"{dotted} = {value!r}: expected {key.allowed()}")
    try:
        float(value)
    except OverflowError:  # an integer beyond the float range (TOML allows any size)
        raise ParameterError(f"{dotted}: integer too large; expected {key.allowed()}") from None
    if not math.isfinite(value):
        raise ParameterError(f"{dotted} = {value}: not a finite number; expected {key.allowed()}")
    if key.kind is int:
        if value != int(value):
            raise ParameterError(f"{dotted} = {value!r}: expected {key.allowed()}")
        value = int(value)
        if key.choices is not None and value not in key.choices:
            raise ParameterError(f"{dotted} = {value!r}: expected {key.allowed()}")
        return value
    value = float(value)
    bad = (
        (key.lo is not None and (value < key.lo or (key.lo_open and value == key.lo)))
        or (key.least_nonzero is not None and 0 < value < key.least_nonzero)
        or (key.hi is not None and (value > key.hi or (key.hi_open and value == key.hi)))
    )
    if bad:
        hint = f" ({key.hint})" if key.hint else ""
        raise ParameterError(f"{dotted} = {value:g}: expected {key.allowed()}{hint}")
    return value


def validate(raw: Mapping[str, Any], *, source: str = "<dict>", base_dir: str = ".") -> Params:
    """Check a nested mapping against :data:`SCHEMA`; fill defaults."""
    if not isinstance(raw, Mapping):
        raise ParameterError(f"{source}: a parameter set is a table of sections")
    for section in raw:
        if section not in SCHEMA:
            raise ParameterError(
                f"[{_shown(section)}]: unknown section in {source}; allowed: {', '.join(SCHEMA)}")
        if not isinstance(raw[section], Mapping):
            raise ParameterError(f"{section}: must be a [section] table of keys in {source}")
    for section in _REQUIRED_SECTIONS:
        if section not in raw:
            raise ParameterError(f"[{section}]: missing section in {source}")
    values: dict[str, dict[str, Any]] = {}
    for section, keys in SCHEMA.items():
        given = dict(raw.get(section, {}))
        known = {k.name for k in keys}
        for name in given:
            if name not in known:
                raise ParameterError(
                    f"{section}.{_shown(name)}: unknown key in {source}; "
                    f"allowed in [{section}]: {', '.join(sorted(known))}")
        out: dict[str, Any] = {}
        for key in keys:
            placeholder = key.default if key.default is not None else 0.0
            unused = (key.required_if is not None
                      and given.get(key.required_if[0], _default(section, key.required_if[0]))
                      != key.required_if[1])
            if key.name in given and unused and given[key.name] == placeholder:
                # the placeholder a written set carries for a key its law does not use
                out[key.name] = placeholder
            elif key.name in given:
                out[key.name] = _check_value(section, key, given[key.name])
            elif key.required_if is not None:
                ref, want = key.required_if
                ref_value = given.get(ref, _default(section, ref))
                if ref_value == want:
                    raise ParameterError(
                        f"{section}.{key.name}: missing key in {source} "
                        f"(required when {section}.{ref} = {want!r}); expected {key.allowed()}")
                out[key.name] = key.default if key.default is not None else 0.0
            elif key.default is None:
                raise ParameterError(
                    f"{section}.{key.name}: missing key in {source}; expected {key.allowed()}")
            else:
                out[key.name] = key.default
        values[section] = out
    _cross_checks(values, source)
    _digital_checks(values)
    params = Params(values=values, source=source, base_dir=base_dir)
    if values["magnet"]["law"] == "table":
        _check_force_map(params)
    return params


def _check_force_map(params: Params) -> None:
    """A tabulated force map is read and checked with the set, not at its first use."""
    from ._forcemap import read_force_map
    from .errors import DataFileError

    try:
        read_force_map(params.table_path())
    except DataFileError as exc:
        raise ParameterError(f"magnet.table = {_shown(params['magnet.table'])}: {exc}") \
            from None


def _default(section: str, name: str) -> Any:
    for key in SCHEMA[section]:
        if key.name == name:
            return key.default
    raise KeyError(name)


def _cross_checks(v: dict[str, dict[str, Any]], source: str) -> None:
    f, p, t = v["friction"], v["plant"], v["target"]
    if f["Fs"] < f["Fc"]:
        raise ParameterError(
            f"friction.Fs = {f['Fs']:g} N is below friction.Fc = {f['Fc']:g} N: "
            f"static friction must be >= Coulomb friction (raise Fs or lower Fc)")
    if p["x_min"] >= p["x_max"]:
        raise ParameterError(
            f"plant.x_min = {p['x_min']:g} m must be below plant.x_max = {p['x_max']:g} m")
    if p["x_max"] - p["x_min"] < 1e-6:
        raise ParameterError(
            f"plant.x_max - plant.x_min = {p['x_max'] - p['x_min']:g} m: the stroke "
            f"must be at least 1 um (a valve opens by millimetres)")
    if p["x_max"] >= p["xM"]:
        raise ParameterError(
            f"plant.x_max = {p['x_max']:g} m: the lower stop must lie inside (0, xM) "
            f"= (0, {p['xM']:g}) m")
    x0 = 0.5 * p["xM"]
    if not p["x_min"] < x0 < p["x_max"]:
        raise ParameterError(
            f"plant.xM = {p['xM']:g} m: the rest position x0 = xM/2 = {x0:g} m must lie "
            f"between the stops ({p['x_min']:g}, {p['x_max']:g}) m")
    for name in ("x_open", "x_closed"):
        if not p["x_min"] <= t[name] <= p["x_max"]:
            raise ParameterError(
                f"target.{name} = {t[name]:g} m lies outside the stroke "
                f"[{p['x_min']:g}, {p['x_max']:g}] m")
    stroke = p["x_max"] - p["x_min"]
    if t["rx"] < RX_MIN_OF_STROKE * stroke:
        raise ParameterError(
            f"target.rx = {t['rx']:g} m: the target radius must be at least 1/1000 of the "
            f"stroke plant.x_max - plant.x_min = {stroke:g} m, i.e. "
            f"{RX_MIN_OF_STROKE * stroke:g} m (finer than a position sensor resolves)")
    m = v["magnet"]
    if m["law"] == "table" and not m["table"]:
        raise ParameterError("magnet.table: missing CSV path (required when magnet.law = 'table')")


def _digital_checks(v: dict[str, dict[str, Any]]) -> None:
    """Cross-checks of the [coil] and [sensor] sections (digital loop)."""
    co, se, m = v["coil"], v["sensor"], v["magnet"]
    if co["outer_band"] <= co["band"]:
        raise ParameterError(
            f"coil.outer_band = {co['outer_band']:g} A must exceed coil.band = "
            f"{co['band']:g} A (the outer band of a double-band hysteresis controller)")
    if co["outer_band"] >= m["Imax"]:
        raise ParameterError(
            f"coil.outer_band = {co['outer_band']:g} A must be below magnet.Imax = "
            f"{m['Imax']:g} A (current references are clipped to Imax - outer_band)")
    if co["L_leak"] == 0 and (co["L_c"] == 0 or co["L_g0"] == 0):
        raise ParameterError(
            "coil.L_leak = 0: with L_c = 0 or L_g0 = 0 the inductance is zero or unbounded; "
            "give a positive L_leak, or positive L_c and L_g0")
    # the smallest inductance is at the widest gap either coil sees: x for the upper
    # coil, xM - x for the lower one
    p = v["plant"]
    g_wide = max(p["x_max"], p["xM"] - p["x_min"])
    l_min = co["L_leak"] + co["L_c"] / (g_wide + co["L_g0"])
    if l_min < L_MIN:
        raise ParameterError(
            f"coil.L_leak + coil.L_c / (g + coil.L_g0) = {l_min:g} H at the widest gap "
            f"g = {g_wide:g} m: the coil inductance must be at least {L_MIN:g} H "
            f"(raise coil.L_leak or coil.L_c)")
    ramp = 2.0 * co["band"] * l_min / co["V"]
    if ramp < SWITCH_RAMP_MIN:
        need = SWITCH_RAMP_MIN * co["V"] / (2.0 * l_min)
        raise ParameterError(
            f"coil.band = {co['band']:g} A: the current crosses the band in 2 band L / V "
            f"= {ramp:.3g} s (L = {l_min:g} H at the widest gap, coil.V = {co['V']:g} V); "
            f"at least {SWITCH_RAMP_MIN:g} s is needed: widen the band to {need:.3g} A or more")
    if se["seed"] < 0:
        raise ParameterError(f"sensor.seed = {se['seed']}: expected an integer >= 0")
    if se["filter_order"] > 0 and se["filter_cutoff"] >= 0.5 / se["sample_period"]:
        raise ParameterError(
            f"sensor.filter_cutoff = {se['filter_cutoff']:g} Hz must be below the Nyquist "
            f"frequency 1/(2 sensor.sample_period) = {0.5 / se['sample_period']:g} Hz")
    ratio = RATE_PER_CUTOFF_MAX.get(se["filter_order"])
    if ratio is not None and se["filter_cutoff"] * ratio * se["sample_period"] < 1.0:
        least = 1.0 / (ratio * se["sample_period"])
        raise ParameterError(
            f"sensor.filter_cutoff = {se['filter_cutoff']:g} Hz: a low-pass of order "
            f"sensor.filter_order = {se['filter_order']} needs at least 1/{ratio:g} of the "
            f"sample rate 1/sensor.sample_period, i.e. {least:.4g} Hz (slower, its "
            f"coefficients are numerically unstable); raise the cut-off or lower the order")


# -- loading ---------------------------------------------------------------
def available_presets() -> list[str]:
    folder = resources.files("emva") / "presets"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def _read_toml_text(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{source}: not a valid TOML file ({exc})") from None


def parse_override(text: str) -> tuple[str, Any]:
    """``"friction.Fc=3.5"`` -> ``("friction.Fc", 3.5)``. Values are TOML."""
    if "=" not in text:
        raise ParameterError(f"override {text!r}: expected section.key=value, e.g. friction.Fc=3.5")
    key, _, value = text.partition("=")
    key, value = key.strip(), value.strip()
    if key.count(".") != 1:
        raise ParameterError(f"override {text!r}: the key must be section.key, e.g. friction.Fc")
    low = value.lower()
    if low in ("nan", "+nan", "-nan", "inf", "+inf", "-inf"):
        parsed: Any = float(low)
    else:
        try:
            parsed = tomllib.loads(f"v = {value}")["v"]
        except tomllib.TOMLDecodeError:
            parsed = value  # a bare word: a string choice such as law=table
    return key, parsed


def load_params(
    path: str | Path | None = None,
    *,
    preset: str | None = None,
    overrides: Iterable[str] | Mapping[str, Any] | None = None,
) -> Params:
    """Load a parameter file or a shipped preset (default ``dibernardo2012``).

    ``overrides`` are ``"section.key=value"`` strings or a mapping.
    """
    if path is not None and preset is not None:
        raise ParameterError("give either a parameter file or a preset, not both")
    if path is not None:
        p = Path(path)
        try:
            text = p.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise ParameterError(f"{path}: cannot read the parameter file ({exc})") from None
        raw = _read_toml_text(text, str(path))
        source, base_dir = str(path), str(p.resolve().parent)
    else:
        name = preset or "dibernardo2012"
        if name not in available_presets():
            raise ParameterError(
                f"preset {name}: unknown preset; available: {', '.join(available_presets())}")
        res = resources.files("emva") / "presets" / f"{name}.toml"
        raw = _read_toml_text(res.read_text(encoding="utf-8"), f"preset {name}")
        source = f"preset {name}"
        base_dir = str(Path(str(res)).parent)
    params = validate(raw, source=source, base_dir=base_dir)
    if overrides:
        if isinstance(overrides, Mapping):
            changes = dict(overrides)
        else:
            changes = dict(parse_override(o) for o in overrides)
        params = params.replace(changes)
    return params


def describe_schema() -> list[dict[str, Any]]:
    """Rows (section, key, unit, default, allowed, doc) for documentation."""
    rows = []
    for section, keys in SCHEMA.items():
        for key in keys:
            rows.append({
                "section": section, "key": key.name, "unit": key.unit,
                "default": key.default, "allowed": key.allowed(), "doc": key.doc,
                "section_doc": _SECTION_DOCS[section],
            })
    return rows
