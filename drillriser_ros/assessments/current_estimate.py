"""The surface current that explains measured flex-joint angles (no ROS imports).

The forward model is the engine's static equilibrium at a known vessel offset and top
tension with the surface velocity of the case's current law overridden
(:class:`StaticAngles`); :func:`estimate_current` fits that velocity (east, north) [m/s] to
the mean measured angles of the upper and lower flex joints by Gauss-Newton
(:func:`scipy.optimize.least_squares`, each evaluation a static solve warm-started from the
last). Only the surface velocity is fitted: the law's shape (the 1/7 power profile and the
wind drift of the present wind) is kept, because two joints with two axes each cannot tell
a shape parameter from the speed (docs/assimilation.md).

    model = StaticAngles(case)
    est = estimate_current(model, measured_rad, offset_m=(5.0, 0.0), guess=(0.5, 0.0))
    est.speed, est.direction_deg, est.speed_std, est.fit_rms_deg

The uncertainty comes from the Jacobian at the solution: covariance
``sigma^2 (J^T J)^-1`` with ``sigma`` the larger of the angle noise given and the fit's
residual standard error, mapped to speed and direction. A residual that no current
explains (a biased or stuck sensor) leaves a fit RMS above the noise:
:attr:`CurrentEstimate.poor_fit`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..case.schema import Case
from ..engine.integrator import StepFailed
from ..engine.postpro import Snapshot, snapshot
from ..engine.twin import Twin
from .operability import prescribed_at_offset

#: The measured angles, in this order everywhere: each joint's inclination projected on
#: the xz and yz planes [rad] (the names of ``riser/joint_states``).
ANGLE_NAMES: tuple[str, ...] = ("upper_flex_joint_x", "upper_flex_joint_y",
                                "lower_flex_joint_x", "lower_flex_joint_y")
#: Default standard deviation of one mean measured angle [rad] (0.05 deg: a good
#: inclinometer's repeatability after a 60 s mean).
DEFAULT_ANGLE_STD = math.radians(0.05)
#: Default fit RMS above which the fit is poor [rad] (0.1 deg: twice the angle noise; a
#: 0.5 deg bias on one of four angles leaves about 0.25 deg after a two-parameter fit).
DEFAULT_POOR_FIT = math.radians(0.1)
#: Largest surface speed the fit may return [m/s] (the input bound of sea_state/current).
MAX_SPEED = 5.0
#: Finite-difference step of the Jacobian [m/s] (absolute below 1 m/s, relative above).
DIFF_STEP = 0.01


def joint_angles(snap: Snapshot) -> NDArray:
    """The four angles of :data:`ANGLE_NAMES` of a snapshot [rad] (as ``riser/joint_states``:
    atan of each slope component)."""
    return np.array([math.atan(float(snap.upper_joint[0])), math.atan(float(snap.upper_joint[1])),
                     math.atan(float(snap.lower_joint[0])), math.atan(float(snap.lower_joint[1]))])


class StaticAngles:
    """Flex-joint angles [rad] of the static equilibrium at a surface current (east, north)
    [m/s] and vessel offset (east, north) [m], each solve warm-started from the last.

    ``case`` gives the structure and the current law; the top tensions and weight on bit
    are set with :meth:`set_operating` (the twin's own
    :meth:`~drillriser_ros.engine.twin.Twin.set_operating`), the wind (its drift current)
    with :meth:`set_wind`.
    """

    def __init__(self, case: Case) -> None:
        self.twin = Twin(case, start_static=False)
        self._u = np.zeros(self.twin.structure.ndof)
        self.solves = 0

    def set_operating(self, **values: float) -> None:
        """Top tension ratios [-] or tensions [N], weight on bit [N] (keyword arguments of
        :meth:`drillriser_ros.engine.twin.Twin.set_operating`)."""
        self.twin.set_operating(**values)
        self._u = np.zeros(self.twin.structure.ndof)

    def set_wind(self, wind_velocity: tuple[float, float]) -> None:
        """Wind at 10 m (east, north) [m/s] (the law's drift part)."""
        self.twin.set_inputs(wind_velocity=wind_velocity)

    def __call__(self, current: Sequence[float], offset: Sequence[float]) -> NDArray:
        """The four angles [rad] at surface current ``current`` [m/s] and ``offset`` [m].

        Raises
        ------
        StepFailed
            No static equilibrium.
        """
        tw = self.twin
        tw.set_inputs(current_velocity=(float(current[0]), float(current[1])),
                      current_profile=())
        presc = prescribed_at_offset(tw.structure, np.asarray(offset, float).reshape(2))
        try:
            u, forces, _ = tw.integrator.static(self._u, presc, tw.sea.current)
        except (StepFailed, np.linalg.LinAlgError, FloatingPointError):
            u, forces, _ = tw.integrator.static(np.zeros(tw.structure.ndof), presc,
                                                tw.sea.current)
        self._u = u
        self.solves += 1
        return joint_angles(snapshot(tw.case, tw.structure, 0.0, u, forces))


@dataclass(frozen=True)
class CurrentEstimate:
    """A fitted surface current and what the fit says about it."""

    #: Surface velocity of the current law (east, north) [m/s].
    velocity: tuple[float, float]
    #: Its speed [m/s] and direction of travel [deg counter-clockwise from east, -180..180].
    speed: float
    direction_deg: float
    #: Covariance of (east, north) [m^2/s^2] and of (speed [m/s], direction [deg]).
    covariance: tuple[tuple[float, float], tuple[float, float]]
    covariance_speed_direction: tuple[tuple[float, float], tuple[float, float]]
    #: Standard deviations of speed [m/s] and direction [deg].
    speed_std: float
    direction_std_deg: float
    #: RMS of (measured - model) over the angles used, after the fit [rad].
    fit_rms: float
    #: Per angle of :data:`ANGLE_NAMES`, measured - model after the fit [rad] (NaN: not
    #: measured).
    residuals: tuple[float, ...]
    #: How many angles were used, and the static solves the fit took.
    used: int
    solves: int
    #: Whether the fit's RMS is above the poor-fit threshold it was given.
    poor_fit: bool
    #: "" or why the estimate is not to be trusted (poor fit, too few angles, ...).
    note: str = ""
    #: On a poor fit with three or more angles: the angle whose removal explains the rest
    #: best (the likely biased or stuck sensor), and the fit RMS without it [rad]; "" / NaN
    #: otherwise.
    suspect: str = ""
    suspect_rms: float = math.nan

    @property
    def fit_rms_deg(self) -> float:
        """:attr:`fit_rms` in degrees."""
        return math.degrees(self.fit_rms)

    def worst_angle(self) -> tuple[str, float]:
        """(name, residual [rad]) of the angle with the largest residual after the fit."""
        r = np.asarray(self.residuals, float)
        if not np.any(np.isfinite(r)):
            return "", math.nan
        i = int(np.nanargmax(np.abs(r)))
        return ANGLE_NAMES[i], float(r[i])


def speed_direction_covariance(velocity: Sequence[float], cov: NDArray) -> NDArray:
    """Covariance of (speed [m/s], direction [deg]) from that of (east, north) [m/s] (first
    order: the Jacobian of the polar map; infinite at zero speed)."""
    e, n = float(velocity[0]), float(velocity[1])
    s2 = e * e + n * n
    if s2 <= 0.0:
        return np.full((2, 2), math.inf)
    s = math.sqrt(s2)
    g = np.array([[e / s, n / s], [-n / s2 * math.degrees(1.0), e / s2 * math.degrees(1.0)]])
    return g @ cov @ g.T


def estimate_current(model: StaticAngles, measured: Sequence[float],
                     offset: Sequence[float], guess: Sequence[float] = (0.5, 0.0), *,
                     angle_std: float = DEFAULT_ANGLE_STD,
                     poor_fit: float = DEFAULT_POOR_FIT,
                     prior: Sequence[float] | None = None,
                     prior_std: float = 0.2) -> CurrentEstimate:
    """The surface current (east, north) [m/s] that best explains ``measured``.

    Parameters
    ----------
    model
        The forward model (static angles at a current and offset).
    measured
        Mean measured angles [rad] in :data:`ANGLE_NAMES` order, NaN where not measured.
    offset
        Vessel offset (east, north) [m] of the measurements' mean.
    guess
        Starting surface velocity (east, north) [m/s] (e.g. the last estimate, or the
        case's current); a guess of zero speed is moved to 0.1 m/s east (the angles grow
        with the square of the speed, so their Jacobian vanishes at rest).
    angle_std
        Standard deviation of one measured angle [rad].
    poor_fit
        Fit RMS [rad] above which the estimate is marked :attr:`CurrentEstimate.poor_fit`.
    prior, prior_std
        A measured surface velocity (east, north) [m/s] (an ADCP's) and its standard
        deviation per component [m/s], added as two more residuals; None: no prior.

    Raises
    ------
    ValueError
        Fewer than two angles measured (two unknowns).
    """
    meas = np.asarray(measured, float).reshape(len(ANGLE_NAMES))
    mask = np.isfinite(meas)
    m = int(mask.sum())
    if m < 2:
        raise ValueError(f"need at least 2 measured angles, got {m}")
    off = np.asarray(offset, float).reshape(2)
    x0 = np.asarray(guess, float).reshape(2).copy()
    if not np.all(np.isfinite(x0)) or math.hypot(*x0) < 0.1:
        x0 = np.array([0.1, 0.0])
    pri = None if prior is None else np.asarray(prior, float).reshape(2)
    solves0 = model.solves

    def residual(x: NDArray) -> NDArray:
        r = meas[mask] - model(x, off)[mask]
        if pri is not None:  # in angle units: one prior_std weighs as one angle_std
            r = np.concatenate([r, (pri - x) * (angle_std / prior_std)])
        return r

    # scipy.optimize is imported here, not with the module: it takes 0.1-0.25 s, and the
    # node, the replay and the Rerun hooks import this module for its names
    from scipy.optimize import least_squares

    bound = MAX_SPEED
    fit = least_squares(residual, x0, jac="3-point", diff_step=DIFF_STEP,
                        bounds=([-bound, -bound], [bound, bound]), x_scale=1.0,
                        xtol=1e-8, ftol=1e-10, gtol=1e-10, max_nfev=50)
    x = fit.x
    r_all = np.full(len(ANGLE_NAMES), math.nan)
    r_all[mask] = meas[mask] - model(x, off)[mask]
    r_meas = r_all[mask]
    rms = float(np.sqrt(np.mean(r_meas ** 2)))
    dof = m - 2
    # the residual standard error, where there are more angles than unknowns
    sigma = max(angle_std, float(np.sqrt(np.sum(r_meas ** 2) / dof)) if dof > 0 else 0.0)
    jac = np.asarray(fit.jac, float)[:m]  # the angles' rows (the prior's come next)
    jtj = jac.T @ jac
    if pri is not None:
        jtj = jtj + np.eye(2) * (angle_std / prior_std) ** 2
    try:
        cov = sigma ** 2 * np.linalg.inv(jtj)
    except np.linalg.LinAlgError:
        cov = np.full((2, 2), math.inf)
    sd = speed_direction_covariance(x, cov)
    speed = float(math.hypot(*x))
    direction = float(math.degrees(math.atan2(x[1], x[0])))
    bad = rms > poor_fit
    notes = []
    suspect, suspect_rms = "", math.nan
    if bad:
        name = ANGLE_NAMES[int(np.nanargmax(np.abs(r_all)))]
        text = (f"poor fit: {math.degrees(rms):.3g} deg RMS left, largest residual on {name} "
                f"({math.degrees(float(r_all[ANGLE_NAMES.index(name)])):+.3g} deg): no "
                f"current explains the angles")
        if m >= 3:
            suspect, suspect_rms = _suspect(model, meas, off, x, angle_std)
            text += (f"; without {suspect} the rest fit to {math.degrees(suspect_rms):.3g} "
                     f"deg RMS")
        notes.append(text)
    if dof <= 0:
        notes.append("as many angles as unknowns: a sensor bias cannot be seen")
    if not fit.success:
        notes.append(f"fit did not converge ({fit.message})")
    return CurrentEstimate(
        velocity=(float(x[0]), float(x[1])), speed=speed, direction_deg=direction,
        covariance=((float(cov[0, 0]), float(cov[0, 1])), (float(cov[1, 0]), float(cov[1, 1]))),
        covariance_speed_direction=((float(sd[0, 0]), float(sd[0, 1])),
                                    (float(sd[1, 0]), float(sd[1, 1]))),
        speed_std=float(math.sqrt(max(sd[0, 0], 0.0))),
        direction_std_deg=float(math.sqrt(max(sd[1, 1], 0.0))),
        fit_rms=rms, residuals=tuple(float(v) for v in r_all), used=m,
        solves=model.solves - solves0, poor_fit=bad, note="; ".join(notes), suspect=suspect,
        suspect_rms=suspect_rms)


def _suspect(model: StaticAngles, meas: NDArray, off: NDArray, x0: NDArray,
             angle_std: float) -> tuple[str, float]:
    """(name, fit RMS [rad]) of the angle whose removal leaves the smallest fit RMS."""
    from scipy.optimize import least_squares  # see estimate_current

    best = ("", math.inf)
    for i, name in enumerate(ANGLE_NAMES):
        if not np.isfinite(meas[i]):
            continue
        rest = meas.copy()
        rest[i] = math.nan
        mask = np.isfinite(rest)

        def residual(x: NDArray, rest: NDArray = rest, mask: NDArray = mask) -> NDArray:
            return rest[mask] - model(x, off)[mask]

        fit = least_squares(residual, x0, jac="3-point", diff_step=DIFF_STEP,
                            bounds=([-MAX_SPEED] * 2, [MAX_SPEED] * 2), max_nfev=30)
        rms = float(np.sqrt(np.mean(fit.fun ** 2)))
        if rms < best[1]:
            best = (name, rms)
    return best
