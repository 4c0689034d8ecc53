"""The twin's inputs: the sea, the vessel-offset target and its follower, the supports' motion.

:class:`TwinInputs` holds what the outside world tells the twin (sea state, current, wind,
offset samples), validates it, and turns it into what the structure feels: the flow at the
riser nodes (:class:`.environment.SeaField`), the applied offset of the riser top (the
bounded follower of :mod:`.vessel`) and the prescribed motion of the supported dofs (offset,
the vessel's wave motion, the drill-bit excitation). :class:`.dynamics.Dynamics` steps the
structure under them; :class:`.twin.Twin` is the API over both. No ROS, file or plotting
imports.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from .assembly import DISP, DRILLSTRING, RISER, Structure, X, Y
from .bundles import Excitation, FollowerLimits, Sea
from .environment import SeaField, SeaInputs
from .integrator import FlowFn
from .stepper import fill_prescribed, ramped_sine
from .vessel import TargetSample, follow, new_sample, still_target
from .waves import ramp

#: An empty [0, 2] index array (no drill-bit dofs).
_NO_INDEX = np.zeros((0, 2), dtype=np.int64)


class TwinInputs:
    """Live inputs of one case and the motion they prescribe (see the module docstring)."""

    def __init__(self, case: Case) -> None:
        self.case = case
        self.inputs = SeaInputs.from_case(case)
        #: The latest offset target (east, north) [m].
        self.offset_target = np.array([case.vessel.offset_x, case.vessel.offset_y], float)
        #: The target as the follower sees it (the latest sample and its motion).
        self.target: TargetSample = still_target(self.offset_target, 0.0)
        self.sea: SeaField | None = None
        #: Positions in ``prescribed`` of the (x, y) dofs that move with the vessel and of
        #: the drill-bit dofs [k, 2] (None without a drillstring).
        self.support_index: tuple[NDArray, NDArray | None] = (_NO_INDEX, None)

    def attach(self, structure: Structure) -> None:
        """Find the supported dofs of ``structure`` (after every rebuild); the sea field is
        made for its node heights the first time."""
        s = structure
        pos = {int(d): i for i, d in enumerate(s.prescribed)}
        n = s.nodes - 1

        def where(pipe: int, nodes: range | list[int]) -> NDArray:
            """Positions in ``prescribed`` of the (x, y) displacement dofs [k, 2]."""
            return np.array([[pos[int(s.dof(pipe, comp, DISP)[node])] for comp in (X, Y)]
                             for node in nodes], int).reshape(-1, 2)
        # the riser at the upper flex joint and the housings above it, and the drillstring's
        # top end move with the vessel; the drillstring's lower end with the bit
        vessel = [where(RISER, range(s.riser_last % s.nodes, s.nodes))]
        bit = None
        if s.pipes == 2:
            vessel.append(where(DRILLSTRING, [n]))
            bit = where(DRILLSTRING, [0])
        self.support_index = (np.concatenate(vessel), bit)
        self._n_prescribed = s.prescribed.size
        if self.sea is None:
            self.sea = SeaField(self.case, s.z, self.inputs)

    # ------------------------------------------------------------------ what comes in
    def set(self, t_now: float, *,
            vessel_offset: tuple[float, float] | NDArray | None = None,
            current_velocity: tuple[float, float] | None = None,
            current_profile: NDArray | tuple | None = None,
            wave: tuple[float, float, float] | None = None,
            wind_velocity: tuple[float, float] | None = None) -> None:
        """Take new inputs at model time ``t_now`` [s] (see :meth:`.twin.Twin.set_inputs`).

        Raises
        ------
        ValueError
            For an offset, current or wind that is not two finite numbers, or a wave that is
            not (height >= 0 m, period > 0 s, direction deg).
        """
        if vessel_offset is not None:
            off = np.asarray(vessel_offset, float)
            if off.shape != (2,) or not np.all(np.isfinite(off)):
                raise ValueError(f"vessel_offset must be 2 finite numbers, got {vessel_offset!r}")
            self.offset_target = off.copy()
            vessel = self.case.vessel
            self.target = new_sample(self.target, (float(off[0]), float(off[1])), t_now,
                                     vessel.max_speed, vessel.max_wave_acceleration)
        new = self.inputs
        if current_velocity is not None:
            new = replace(new, current_velocity=_pair(current_velocity, "current_velocity"))
        if wind_velocity is not None:
            new = replace(new, wind_velocity=_pair(wind_velocity, "wind_velocity"))
        if current_profile is not None:
            rows = tuple(tuple(float(c) for c in r) for r in np.asarray(current_profile, float)
                         .reshape(-1, 3)) if len(current_profile) else ()
            new = replace(new, current_profile=rows)
        if wave is not None:
            h, p, d = (float(x) for x in wave)
            if not (math.isfinite(h) and math.isfinite(p) and math.isfinite(d)) or h < 0 or p <= 0:
                raise ValueError(f"wave must be (height >= 0 m, period > 0 s, direction deg), "
                                 f"got {wave!r}")
            new = replace(new, wave_height=h, wave_period=p, wave_direction=d)
        if new != self.inputs:
            self.inputs = new
            self.sea.set(new)

    def hold(self, t: float) -> NDArray:
        """The offset target made a still target at model time ``t`` [s] (a start or a
        resync); returns a copy of it (east, north) [m]."""
        offset = self.offset_target.copy()
        self.target = still_target(offset, t)
        return offset

    # ------------------------------------------------------------------ what it prescribes
    def follow(self, offset: NDArray, rate: NDArray, t: float, dt: float) -> NDArray:
        """The applied offset's displacement, velocity and acceleration [3, 2] (east, north)
        [m, m/s, m/s^2] at t + dt, from ``offset`` [m] and its ``rate`` [m/s] at t [s]."""
        vessel = self.case.vessel
        x1, v1, a1 = follow((float(offset[0]), float(offset[1])),
                            (float(rate[0]), float(rate[1])), self.target, t, dt,
                            vessel.max_speed, vessel.max_acceleration,
                            vessel.max_wave_acceleration)
        return np.array((x1, v1, a1))

    def prescribed(self, t: float, offset: NDArray, phase: float,
                   elapsed: float) -> tuple[NDArray, NDArray, NDArray]:
        """Displacement, velocity and acceleration of the prescribed dofs at time t, for the
        applied vessel offset's displacement, velocity and acceleration ``offset`` [3, 2]
        (east, north) [m, m/s, m/s^2].

        Given analytically (vessel offset from its filter, vessel wave motion and drill-bit
        motion as ramped sines) so the moving supports do not inject the spurious
        acceleration noise that Newmark's relations produce for a prescribed history.
        """
        c = self.case
        ramp_time = c.environment.wave.ramp_time
        amp = c.vessel.wave_motion_amplitude
        wave = ramped_sine(amp, self.sea.omega, phase, elapsed, ramp_time) if amp else \
            (0.0, 0.0, 0.0)
        vessel_idx = self.support_index[0]
        bit_idx, bit_amp, bit_omega, bx, by = self.bit_motion()
        bit = ramped_sine(bit_amp, bit_omega, bit_omega * t, elapsed, ramp_time)
        wd = self.sea.wave_dir
        out = np.zeros((3, self._n_prescribed))
        fill_prescribed(out, vessel_idx, np.asarray(offset, float), wave[0], wave[1],
                        wave[2], float(wd[0]), float(wd[1]), bit_idx, bit[0], bit[1], bit[2],
                        bx, by)
        return out[0], out[1], out[2]

    def prescribed_at_rest(self, offset: NDArray) -> NDArray:
        """Displacements of the prescribed dofs [m] for a riser top held at ``offset``
        (east, north) [m], before any wave or bit motion (a start or a resync)."""
        top = np.zeros((3, 2))
        top[0] = offset
        return self.prescribed(0.0, top, 0.0, 0.0)[0]

    def bit_motion(self) -> tuple[NDArray, float, float, float, float]:
        """Positions in ``prescribed`` of the drill-bit dofs [k, 2] (none without a
        drillstring), the bit's lateral amplitude [m] and angular frequency [rad/s], and
        its direction (east, north)."""
        bit_idx = self.support_index[1]
        if bit_idx is None:
            return _NO_INDEX, 0.0, 0.0, 0.0, 0.0
        ds = self.case.drillstring
        f_bit = ds.bit_frequency or abs(ds.rpm) / 60.0
        r = math.radians(ds.bit_direction)
        return bit_idx, float(ds.bit_amplitude), 2 * math.pi * f_bit, math.cos(r), math.sin(r)

    def flow_fn(self, t_ref: float, phase_ref: float, elapsed_ref: float) -> FlowFn:
        """Flow at time t for a wave phase [rad] and ramp clock [s] known at t_ref [s]."""
        omega = self.sea.omega
        ramp_time = self.case.environment.wave.ramp_time

        def flow(t: float) -> tuple[NDArray, NDArray]:
            scale = ramp(elapsed_ref + t - t_ref, ramp_time)
            return self.sea.flow(phase_ref + omega * (t - t_ref), scale)
        return flow

    # ------------------------------------------------------------------ for the kernels
    def sea_bundle(self) -> Sea:
        """The sea as :func:`.stepper.substep_loop` takes it."""
        sea = self.sea
        return Sea(np.ascontiguousarray(sea.current, float),
                   np.ascontiguousarray(sea.attenuation, float), float(sea.wave_dir[0]),
                   float(sea.wave_dir[1]), float(sea.omega), float(sea.inputs.wave_height),
                   float(self.case.environment.wave.ramp_time))

    def excitation(self) -> Excitation:
        """The vessel's wave motion and the bit excitation as the substep loop takes them."""
        bit_idx, bit_amp, bit_omega, bx, by = self.bit_motion()
        return Excitation(float(self.case.vessel.wave_motion_amplitude), self.support_index[0],
                          bit_idx, bit_amp, bit_omega, bx, by)

    def limits(self) -> FollowerLimits:
        """The follower's bounds as the substep loop takes them."""
        vessel = self.case.vessel
        return FollowerLimits(float(vessel.max_speed), float(vessel.max_acceleration),
                              float(vessel.max_wave_acceleration))


def _pair(value: tuple[float, float] | NDArray, name: str) -> tuple[float, float]:
    arr = np.asarray(value, float)
    if arr.shape != (2,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be 2 finite numbers, got {value!r}")
    return float(arr[0]), float(arr[1])
