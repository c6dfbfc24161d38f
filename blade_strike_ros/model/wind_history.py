"""Time-varying wind over the deck: a sampled history, linearly interpolated.

A :class:`WindHistory` holds the air velocity over the deck in the **ship frame** (REP-103:
x forward, y left/port, z up) [m/s], as on the ``wind`` topic, at sample times [s] counted
from the **start of the run** (``BladeStrikeSimulator.run``: the profile start;
:func:`~blade_strike_ros.model.simulator.predict`: the start of the look-ahead). Between
samples the three components are interpolated linearly; before the first sample and after
the last the end values are held. The ship's airwake (the settings' gust model, eqs. 10-12)
acts on the instantaneous wind, i.e. the interpolated vector converted to
(V_wod, psi_wod, V_vert) by :func:`~blade_strike_ros.model.environment.wod_from_ship_vector`.

Exactness: where the interpolation weight is 0 (at a sample time, and when held) or the two
bracketing samples are equal, the wind *is* that sample's :class:`WindOverDeck` (no
conversion round trip), so a constant history gives bit for bit the run of the constant wind.

The compiled kernels evaluate the same expressions (:func:`wind_vector`,
``kernels._wind_at``) from :meth:`WindHistory.tables`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from blade_strike_ros.errors import ConfigError
from blade_strike_ros.model.environment import (
    WindOverDeck,
    ship_vector_from_wod,
    wod_from_ship_vector,
)

#: Length of the wind vector of the kernels: (V_wod, cos psi_wod, sin psi_wod, psi_wod, V_vert).
WIND_VECTOR_SIZE = 5


def wind_vector(wod: WindOverDeck) -> np.ndarray:
    """The kernels' wind vector (V_wod [m/s], cos psi_wod, sin psi_wod, psi_wod [rad], V_vert [m/s])."""
    return np.array([wod.speed_m_s, math.cos(wod.direction_rad), math.sin(wod.direction_rad),
                     wod.direction_rad, wod.vertical_m_s])


class SampledWind(Protocol):
    """Any wind history with ``times_s`` (n,) [s] and ship-frame ``velocity_m_s`` (n, 3) [m/s]
    (e.g. :class:`blade_strike_ros.model.turbulence.WindHistory`).
    """

    @property
    def times_s(self) -> np.ndarray:
        """Sample times (n,) [s]."""
        ...

    @property
    def velocity_m_s(self) -> np.ndarray:
        """Ship-frame air velocity (n, 3) [m/s]."""
        ...


@dataclass(frozen=True)
class WindHistory:
    """Ship-frame air velocity over the deck at sample times, linearly interpolated, held at the ends.

    Attributes
    ----------
    time_s
        (n,) strictly increasing sample times [s] from the start of the run (n >= 1; any
        finite values, also negative or beyond the run).
    air_velocity_m_s
        (n, 3) air velocity over the deck in the ship frame (x forward, y port, z up) [m/s].
    """

    time_s: np.ndarray
    air_velocity_m_s: np.ndarray
    _wods: tuple[WindOverDeck, ...] | None = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        t = np.array(self.time_s, dtype=float, ndmin=1)
        v = np.array(self.air_velocity_m_s, dtype=float)
        if t.ndim != 1 or t.size < 1:
            raise ConfigError("wind history time_s: expected a 1-D array of >= 1 sample times [s]")
        if v.shape != (t.size, 3):
            raise ConfigError(f"wind history air_velocity_m_s: expected shape ({t.size}, 3) [m/s] "
                              f"(x forward, y port, z up), got {v.shape}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v))):
            raise ConfigError("wind history: time_s and air_velocity_m_s must be finite")
        if np.any(np.diff(t) <= 0.0):
            raise ConfigError("wind history time_s: must be strictly increasing")
        t.setflags(write=False)
        v.setflags(write=False)
        object.__setattr__(self, "time_s", t)
        object.__setattr__(self, "air_velocity_m_s", v)
        object.__setattr__(self, "_wods", None)  # the samples' WindOverDeck, made when first needed

    def _samples(self) -> tuple[WindOverDeck, ...]:
        """The samples as :class:`WindOverDeck` (:func:`wod_from_ship_vector` of each vector,
        or those given to :meth:`from_wods`), made once.
        """
        if self._wods is None:
            object.__setattr__(self, "_wods", tuple(wod_from_ship_vector(row) for row in self.air_velocity_m_s))
        return self._wods  # type: ignore[return-value]

    # ------------------------------------------------------------ builders
    @staticmethod
    def constant(wod: WindOverDeck) -> WindHistory:
        """One sample: the constant wind ``wod`` (the same run as passing ``wod`` itself)."""
        return WindHistory.from_wods([0.0], [wod])

    @staticmethod
    def from_wods(time_s: Sequence[float] | np.ndarray, wods: Sequence[WindOverDeck]) -> WindHistory:
        """From :class:`WindOverDeck` samples; each sample is kept exactly (no round trip)."""
        if len(wods) != len(np.atleast_1d(time_s)):
            raise ConfigError("wind history: one WindOverDeck per sample time expected")
        hist = WindHistory(np.asarray(time_s, dtype=float), np.array([ship_vector_from_wod(w) for w in wods]))
        object.__setattr__(hist, "_wods", tuple(wods))
        return hist

    def shifted(self, offset_s: float) -> WindHistory:
        """The same history with ``offset_s`` added to the sample times (same samples)."""
        hist = WindHistory(self.time_s + float(offset_s), self.air_velocity_m_s)
        object.__setattr__(hist, "_wods", self._wods)
        return hist

    # ------------------------------------------------------------ evaluation
    def _bracket(self, t_s: float) -> tuple[int, float]:
        """(i, f): the wind at ``t_s`` lies between samples i and i + 1 at weight f (f = 0: sample i)."""
        t = self.time_s
        n = t.size
        if n == 1 or t_s <= t[0]:
            return 0, 0.0
        if t_s >= t[n - 1]:
            return n - 1, 0.0
        i = int(np.searchsorted(t, t_s, side="right")) - 1
        return i, float((t_s - t[i]) / (t[i + 1] - t[i]))

    def at(self, t_s: float) -> WindOverDeck:
        """The wind over deck at ``t_s`` [s] (time from the start of the run)."""
        i, f = self._bracket(float(t_s))
        v = self.air_velocity_m_s
        if f == 0.0 or bool(np.all(v[i] == v[i + 1])):
            return self._samples()[i]
        return wod_from_ship_vector(v[i] + f * (v[i + 1] - v[i]))

    def ship_vector(self, t_s: float) -> np.ndarray:
        """Interpolated ship-frame air velocity at ``t_s`` [m/s] (held at the ends)."""
        i, f = self._bracket(float(t_s))
        v = self.air_velocity_m_s
        if f == 0.0:
            return v[i].copy()
        return v[i] + f * (v[i + 1] - v[i])

    def tables(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(time (n,), ship vectors (n, 3), kernel wind vectors (n, 5)) for the compiled path.

        The wind vectors are :func:`wind_vector` of the samples' :class:`WindOverDeck`; made
        from the ship vectors directly (the expressions of :func:`wod_from_ship_vector`, same
        floats, no objects: an ensemble's 32 histories of 1500 samples took 0.6 s as objects).
        """
        if self._wods is not None:
            vecs = np.array([wind_vector(w) for w in self._wods])
        else:
            two_pi = 2.0 * math.pi
            rows = []
            for x, y, z in self.air_velocity_m_s.tolist():  # finite (checked)
                speed = math.hypot(x, y)
                direction = math.atan2(y, -x) % two_pi if speed > 0.0 else 0.0
                rows.append((speed, math.cos(direction), math.sin(direction), direction, z))
            vecs = np.array(rows, dtype=np.float64).reshape(-1, WIND_VECTOR_SIZE)
        # writable copies: numba types read-only arrays apart (a second compiled specialisation)
        return np.array(self.time_s, dtype=np.float64), np.array(self.air_velocity_m_s, dtype=np.float64), vecs

    @staticmethod
    def coerce(wind: WindOverDeck | WindHistory | SampledWind) -> WindOverDeck | WindHistory:
        """A :class:`WindOverDeck` or :class:`WindHistory` as is; any history with ``times_s`` and
        ``velocity_m_s`` (e.g. :class:`blade_strike_ros.model.turbulence.WindHistory`) converted.
        """
        if isinstance(wind, (WindOverDeck, WindHistory)):
            return wind
        times, velocity = getattr(wind, "times_s", None), getattr(wind, "velocity_m_s", None)
        if times is None or velocity is None:
            raise ConfigError(f"wind: expected a WindOverDeck or a wind history, got {type(wind).__name__}")
        return WindHistory(np.asarray(times, dtype=float), np.asarray(velocity, dtype=float))

    def mean(self) -> WindOverDeck:
        """Time-weighted mean wind (trapezoid over the samples; the sample itself when n = 1)."""
        if self.time_s.size == 1:
            return self._samples()[0]
        return wod_from_ship_vector(np.trapezoid(self.air_velocity_m_s, self.time_s, axis=0)
                                    / (self.time_s[-1] - self.time_s[0]))
