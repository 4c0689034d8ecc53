"""The sea state at the riser nodes: current profile and wave kinematics, with live inputs."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ..case.schema import Case
from .current import law_profile, table_profile
from .waves import depth_attenuation, wave_number


def direction_vector(deg: float) -> NDArray:
    """Unit vector (east, north) of a direction of travel [deg counter-clockwise from +x]."""
    r = math.radians(deg)
    return np.array([math.cos(r), math.sin(r)])


@dataclass(frozen=True)
class SeaInputs:
    """Environmental inputs that may change live (all in the well frame)."""

    #: Tidal/background surface current velocity (east, north) [m/s].
    current_velocity: tuple[float, float]
    #: Wind velocity at 10 m (east, north) [m/s].
    wind_velocity: tuple[float, float]
    #: Wave height [m], period [s], direction of travel [deg].
    wave_height: float
    wave_period: float
    wave_direction: float
    #: Optional measured current profile rows (depth [m], east, north [m/s]); () for the law.
    current_profile: tuple[tuple[float, float, float], ...] = ()

    @classmethod
    def from_case(cls, case: Case) -> SeaInputs:
        """The case's environment as live inputs."""
        env = case.environment
        cv = env.current.surface_speed * direction_vector(env.current.direction)
        wv = env.wind.speed * direction_vector(env.wind.direction)
        return cls((float(cv[0]), float(cv[1])), (float(wv[0]), float(wv[1])),
                   env.wave.height, env.wave.period, env.wave.direction,
                   env.current.profile)


class SeaField:
    """Current and wave fields evaluated at fixed node heights (recomputed on input change)."""

    def __init__(self, case: Case, z: NDArray, inputs: SeaInputs | None = None) -> None:
        self.case = case
        self.z = z
        self.set(inputs or SeaInputs.from_case(case))

    def set(self, inputs: SeaInputs) -> None:
        """Adopt new inputs: rebuild the current profile and the wave attenuation."""
        c = self.case
        self.inputs = inputs
        if inputs.current_profile:
            self.current = table_profile(self.z, c.water_depth,
                                         np.asarray(inputs.current_profile))
        else:
            self.current = law_profile(self.z, c.water_depth, inputs.current_velocity,
                                       inputs.wind_velocity, c.environment.current.wind_factor,
                                       c.environment.current.latitude)
        self.omega = 2 * math.pi / inputs.wave_period
        if c.gravity > 0:
            self.k = wave_number(inputs.wave_period, c.water_depth, c.gravity)
            self.attenuation = depth_attenuation(self.k, self.z, c.water_depth)
        else:  # no gravity, no surface waves (used by weightless verification cases)
            self.k = math.inf
            self.attenuation = np.zeros_like(self.z, dtype=float)
        self.wave_dir = direction_vector(inputs.wave_direction)

    def flow(self, phase: float, wave_scale: float) -> tuple[NDArray, NDArray]:
        """Flow velocity and acceleration [n, 2] at the nodes for wave phase omega t [rad].

        u_w = (omega H / 2) cosh(kz)/sinh(kd) cos(phase) along the wave direction and
        a_w = du_w/dt = -(omega^2 H / 2) cosh(kz)/sinh(kd) sin(phase).
        """
        amp_u = self.omega * self.inputs.wave_height / 2 * wave_scale
        n = self.attenuation.shape[0]
        vel, acc = np.empty((n, 2)), np.empty((n, 2))
        flow_kernel(np.ascontiguousarray(self.current, float),
                     np.ascontiguousarray(self.attenuation, float), float(self.wave_dir[0]),
                     float(self.wave_dir[1]), amp_u * math.cos(phase),
                     -amp_u * self.omega * math.sin(phase), vel, acc)
        return vel, acc


@njit(cache=True, nogil=True)
def flow_kernel(current: NDArray, attenuation: NDArray, dx: float, dy: float, cu: float,
                 ca: float, vel: NDArray, acc: NDArray) -> None:
    """vel = current + cu att d, acc = ca att d at every node (d the wave direction): the
    step's flow in one pass instead of six numpy temporaries (the same operations in the same
    order, so the same numbers)."""
    for i in range(attenuation.shape[0]):
        u = cu * attenuation[i]
        a = ca * attenuation[i]
        vel[i, 0] = current[i, 0] + u * dx
        vel[i, 1] = current[i, 1] + u * dy
        acc[i, 0] = a * dx
        acc[i, 1] = a * dy
