"""Hand tracking in the image with a constant-acceleration Kalman filter (filterpy).

The pointing-gesture recogniser of the seed (lines 7374–7550) works on the trajectory of
the hand: its position, velocity and their change of direction.  This tracker smooths the
skin-blob measurements of one hand into that trajectory.  State x = [u, u̇, ü, v, v̇, v̈]
(pixels, pixels/s, pixels/s²), ordered by dimension as filterpy's ``Q_discrete_white_noise``
with ``order_by_dim=True``; the measurement is the hand's image position z = [u, v].

Shaped like filterpy: :meth:`HandTracker.predict` with the time since the last frame,
:meth:`HandTracker.update` with a measurement or ``None`` when the hand was not seen
(the prediction stands and the uncertainty grows).
"""

from __future__ import annotations

import numpy as np
from filterpy.common import Q_discrete_white_noise
from filterpy.kalman import KalmanFilter
from numpy.typing import NDArray

Vector = NDArray[np.float64]


def transition(dt: float) -> Vector:
    """F for one axis block (position, velocity, acceleration), both axes, ``(6, 6)``."""
    block = np.array([[1.0, dt, 0.5 * dt * dt], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    return np.kron(np.eye(2), block)


#: H picks the positions u and v out of the state.
MEASURE = np.array([[1.0, 0, 0, 0, 0, 0], [0, 0, 0, 1.0, 0, 0]])


class HandTracker:
    """One hand's image trajectory.

    Parameters
    ----------
    start : (float, float)
        First measured position, pixels.
    measurement_noise : float
        Standard deviation of a measured position, pixels.
    jerk : float
        Spectral density of the white-noise jerk that drives the acceleration, px²/s⁵:
        how quickly the hand may change its acceleration.  The default smooths a hand
        raised to point (about 17 % below the measurement noise on the simulated
        sequences) and still follows a wave at 2 Hz within 1.5 times the noise.
    """

    def __init__(
        self, start: tuple[float, float], measurement_noise: float = 3.0, jerk: float = 1e5
    ) -> None:
        if not measurement_noise > 0:
            raise ValueError(f"measurement_noise must be positive, found {measurement_noise}")
        if not jerk > 0:
            raise ValueError(f"jerk must be positive, found {jerk}")
        self.jerk = jerk
        self.kf = KalmanFilter(dim_x=6, dim_z=2)
        self.kf.x = np.array([start[0], 0.0, 0.0, start[1], 0.0, 0.0])
        # unknown velocity and acceleration at the start: a hand moves up to ~1000 px/s
        self.kf.P = np.diag([measurement_noise**2, 500.0**2, 2000.0**2] * 2)
        self.kf.H = MEASURE
        self.kf.R = np.eye(2) * measurement_noise**2
        self.missed = 0

    @property
    def x(self) -> Vector:
        """Posterior state [u, u̇, ü, v, v̇, v̈]."""
        return np.asarray(self.kf.x, dtype=float)

    @property
    def P(self) -> Vector:
        return np.asarray(self.kf.P, dtype=float)

    @property
    def position(self) -> tuple[float, float]:
        return float(self.kf.x[0]), float(self.kf.x[3])

    @property
    def velocity(self) -> tuple[float, float]:
        return float(self.kf.x[1]), float(self.kf.x[4])

    def predict(self, dt: float) -> None:
        """Advance the state by ``dt`` seconds: x = F x, P = F P Fᵀ + Q."""
        if not dt > 0:
            raise ValueError(f"dt must be positive, found {dt}")
        self.kf.F = transition(dt)
        self.kf.Q = Q_discrete_white_noise(dim=3, dt=dt, var=self.jerk, block_size=2)
        self.kf.predict()

    def update(self, z: tuple[float, float] | None) -> None:
        """Correct with a measured position (K = P Hᵀ S⁻¹), or keep the prediction (None)."""
        if z is None:
            self.missed += 1
            self.kf.update(None)  # filterpy: posterior = prior
            return
        self.missed = 0
        self.kf.update(np.asarray(z, dtype=float))
