"""Case configuration: frozen dataclasses with units, ranges and one validating loader.

Every field carries its unit and its allowed range in ``metadata``; :func:`case_from_dict`
is the one place where a plain mapping (read from YAML by :mod:`drillriser_ros.io.case_file`
or from ROS parameters) becomes a :class:`Case`. It rejects unknown keys and out-of-range
values with a :class:`ConfigError` that names the dotted key, the value and the allowed range.

Conventions: SI units inside; directions are the direction of travel in degrees
counter-clockwise from +x (east) in the ``well`` frame (origin at the wellhead, z up).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar, get_type_hints

INF = math.inf
#: Choices of ``drillstring.end_condition``.
END_CONDITIONS = ("rig", "paper")
#: S-N curves a case may name: DNV-RP-C203 (2011/2016) Tables 2-1 and 2-2, the table of
#: :mod:`drillriser_ros.assessments.sn_curves` (a test checks that the two agree).
SN_CURVE_NAMES = ("B1", "C", "D", "E", "F", "F1", "F3")
#: Environments of those curves: in air, or in seawater with cathodic protection.
SN_ENVIRONMENTS = ("air", "seawater_cp")


class ConfigError(ValueError):
    """A configuration key or value is not acceptable."""


def field_spec(default: Any, unit: str, lo: float = -INF, hi: float = INF, doc: str = "",
       lo_open: bool = False) -> Any:
    """A dataclass field with unit, range and a one-line description."""
    return field(default=default, metadata={"unit": unit, "lo": lo, "hi": hi,
                                            "lo_open": lo_open, "doc": doc})


#: Short name of :func:`field_spec` for the schema's own fields.
_f = field_spec


@dataclass(frozen=True)
class Pipe:
    """Cross-section and material of a pipe string (riser or drillstring)."""

    #: Outer diameter of the pipe [m].
    outer_diameter: float = _f(0.5334, "m", 0.0, 5.0, "outer diameter", lo_open=True)
    #: Wall thickness [m]; must be less than half the outer diameter.
    wall_thickness: float = _f(0.0191, "m", 0.0, 1.0, "wall thickness", lo_open=True)
    #: Steel density [kg/m^3].
    density: float = _f(7850.0, "kg/m^3", 100.0, 30000.0, "material density")
    #: Young's modulus [Pa].
    youngs_modulus: float = _f(210e9, "Pa", 1e6, 1e13, "elastic modulus", lo_open=True)
    #: Specified minimum yield strength [Pa] (used for utilisation; X80 riser default).
    yield_strength: float = _f(552e6, "Pa", 1e6, 5e9, "yield strength", lo_open=True)
    #: Top tension as a multiple of the string's total submerged weight [-].
    top_tension_ratio: float = _f(1.2, "-", 0.0, 10.0, "top tension ratio")
    #: Top effective tension in newtons [N]; 0 means "use top_tension_ratio". Give one of
    #: the two (a case that sets both is refused).
    top_tension: float = _f(0.0, "N", 0.0, 1e9, "top tension in newtons (0: use the ratio)")


@dataclass(frozen=True)
class Riser(Pipe):
    """The marine drilling riser: pipe plus flex joints and buoyancy modules."""

    #: Buoyancy-module uplift as a fraction of the bare joint's weight in seawater [-].
    buoyancy_factor: float = _f(0.9, "-", 0.0, 2.0, "buoyancy factor B_f")
    #: Lowest height above the mudline covered by buoyancy modules [m].
    buoyancy_bottom: float = _f(0.0, "m", 0.0, INF, "buoyed length starts at this height")
    #: Highest height above the mudline covered by buoyancy modules [m]; inf = to the top.
    buoyancy_top: float = _f(INF, "m", 0.0, INF, "buoyed length ends at this height")
    #: Hydrodynamic (drag/inertia) diameter of the bare joints [m]; 0 means "use the outer
    #: diameter".
    hydrodynamic_diameter: float = _f(0.0, "m", 0.0, 10.0, "diameter seen by Morison loads")
    #: Density of the buoyancy-module material [kg/m^3]: syntactic foam rated for the water
    #: depth, typically 400-600 kg/m^3 for 1000-3000 m (docs/model.md, "Buoyancy modules").
    buoyancy_density: float = _f(500.0, "kg/m^3", 0.0, 2000.0,
                                 "buoyancy-module (syntactic foam) density", lo_open=True)
    #: Hydrodynamic (drag/inertia/added-mass) diameter of the buoyed joints [m]; 0 means
    #: "the module's outer diameter", which follows from the uplift asked for.
    buoyed_hydrodynamic_diameter: float = _f(0.0, "m", 0.0, 10.0,
                                             "diameter of buoyed joints seen by Morison loads")
    #: Rotational stiffness of the upper flex joint [N m/rad].
    upper_joint_stiffness: float = _f(5.0e6, "N m/rad", 0.0, 1e12, "upper flex joint k_t")
    #: Rotational stiffness of the lower flex joint [N m/rad].
    lower_joint_stiffness: float = _f(7.3e6, "N m/rad", 0.0, 1e12, "lower flex joint k_b")


@dataclass(frozen=True)
class Drillstring(Pipe):
    """The drillstring inside the riser (drill pipe over the riser span)."""

    #: Whether the drillstring is modelled (False gives the riser-alone model).
    enabled: bool = True
    outer_diameter: float = _f(0.1492, "m", 0.0, 5.0, "outer diameter", lo_open=True)
    wall_thickness: float = _f(0.00917, "m", 0.0, 1.0, "wall thickness", lo_open=True)
    yield_strength: float = _f(517e6, "Pa", 1e6, 5e9, "yield strength (S-135: 931 MPa)",
                               lo_open=True)
    top_tension_ratio: float = _f(1.0, "-", 0.0, 10.0, "hook load / submerged weight")
    #: Hook load off bottom [N] (the string hanging free); the weight on bit is subtracted
    #: from it, T_top = top_tension - weight_on_bit. 0 means "use top_tension_ratio".
    top_tension: float = _f(0.0, "N", 0.0, 1e9,
                            "hook load off bottom in newtons (0: use the ratio)")
    #: Weight on bit [N]: compression taken at the lower end of the modelled string.
    weight_on_bit: float = _f(0.0, "N", 0.0, 5e6, "weight on bit")
    #: Rotary speed [rev/min]; sets the surface speed seen by wall friction.
    rpm: float = _f(60.0, "rev/min", -1000.0, 1000.0, "rotary speed")
    #: Amplitude of the lateral drill-bit excitation at the lower end [m] (Eq. 12).
    bit_amplitude: float = _f(0.02, "m", 0.0, 1.0, "drill-bit lateral amplitude A")
    #: Frequency of the drill-bit excitation [Hz]; 0 means "the rotary frequency rpm/60".
    bit_frequency: float = _f(0.0, "Hz", 0.0, 100.0, "drill-bit frequency Omega/2pi")
    #: Direction of the drill-bit excitation [deg counter-clockwise from +x].
    bit_direction: float = _f(0.0, "deg", -360.0, 360.0, "drill-bit motion direction")
    #: Added-mass coefficient of the drillstring moving in annulus mud [-].
    added_mass_coefficient: float = _f(1.0, "-", 0.0, 10.0, "annulus added mass C_a")
    #: Ends of the modelled drillstring: ``"rig"`` runs it on through the BOP stack into the
    #: casing below the lower flex joint and through the diverter to the rotary table above
    #: the upper one; ``"paper"`` clamps it vertical at both flex joints (Eq. 12 read
    #: literally). See docs/model.md, "Drillstring ends".
    end_condition: str = "rig"
    #: Lower flex joint to the wellhead connector (LMRP + BOP stack) [m] (rig ends).
    stack_height: float = _f(15.0, "m", 0.0, 100.0, "BOP stack height below the lower flex joint")
    #: Bore of the BOP stack and wellhead [m] (18-3/4 in = 0.4763 m).
    stack_bore: float = _f(0.4763, "m", 0.0, 2.0, "BOP stack / wellhead bore", lo_open=True)
    #: Drillstring modelled below the wellhead inside the casing [m] (rig ends).
    casing_length: float = _f(30.0, "m", 0.0, 1000.0, "casing length modelled below the wellhead")
    #: Casing inner diameter [m] (13-3/8 in 68 lb/ft casing: 12.415 in = 0.3153 m).
    casing_bore: float = _f(0.3153, "m", 0.0, 2.0, "casing inner diameter", lo_open=True)
    #: Upper flex joint to the rotary table (diverter housing, drill floor) [m] (rig ends).
    floor_height: float = _f(10.0, "m", 0.0, 100.0,
                             "rotary table height above the upper flex joint")
    #: Bore of the diverter housing and rotary table above the upper flex joint [m].
    diverter_bore: float = _f(0.4953, "m", 0.0, 2.0, "diverter / rotary table bore",
                              lo_open=True)


@dataclass(frozen=True)
class Contact:
    """Spring-friction units across the annulus gap (Eqs. 6-7)."""

    #: Distributed contact stiffness [N/m per m of pipe] (the paper's K(z)).
    stiffness: float = _f(1.8e7, "N/m/m", 0.0, 1e12, "contact stiffness per unit length",
                          lo_open=True)
    #: Coulomb friction coefficient [-].
    friction: float = _f(0.05, "-", 0.0, 2.0, "friction coefficient mu")
    #: Half-width of the rounding of the contact switch about the gap [m] (0: sharp).
    smoothing: float = _f(0.002, "m", 0.0, 0.1, "contact switch rounding half-width")
    #: Regularisation velocity of Coulomb friction [m/s].
    slip_velocity: float = _f(0.01, "m/s", 0.0, 10.0, "friction regularisation velocity",
                              lo_open=True)
    #: Critical damping ratio zeta of each unit's normal dashpot, c = 2 zeta sqrt(K m) with m
    #: the two pipes' lumped masses in series [-] (docs/model.md "Contact damping"; 0: none).
    damping_ratio: float = _f(0.2, "-", 0.0, 0.99, "contact normal damping ratio")


@dataclass(frozen=True)
class Fluids:
    """Seawater, drilling fluid and Morison coefficients."""

    seawater_density: float = _f(1050.0, "kg/m^3", 0.0, 2000.0, "seawater density")
    mud_density: float = _f(1200.0, "kg/m^3", 0.0, 3000.0, "drilling fluid density")
    drag_coefficient: float = _f(0.7, "-", 0.0, 5.0, "Morison drag coefficient C_d")
    inertia_coefficient: float = _f(2.0, "-", 1.0, 5.0, "Morison inertia coefficient C_m")


@dataclass(frozen=True)
class Current:
    """Current profile: Eq. 1 (wind-driven Ekman layer + 1/7 power-law tidal part) or a table."""

    #: Surface speed of the tidal/background part v_t [m/s] (the wind part adds to it).
    surface_speed: float = _f(1.2, "m/s", 0.0, 5.0, "tidal current speed at the surface v_t")
    #: Direction of travel [deg counter-clockwise from +x].
    direction: float = _f(0.0, "deg", -360.0, 360.0, "current direction of travel")
    #: Wind factor K_w: wind-driven surface current per unit wind speed [-].
    wind_factor: float = _f(0.03, "-", 0.0, 0.2, "wind factor K_w")
    #: Geographic latitude [deg] (Ekman friction depth, Eq. 2).
    latitude: float = _f(20.0, "deg", 0.1, 90.0, "latitude phi", lo_open=True)
    #: Optional measured profile rows (depth below surface [m], east [m/s], north [m/s]).
    profile: tuple[tuple[float, float, float], ...] = ()


@dataclass(frozen=True)
class Wave:
    """Regular Airy wave (Eqs. 3-4 with finite-depth dispersion)."""

    #: Wave height H, crest to trough [m] (see docs/model.md on "amplitude").
    height: float = _f(3.0, "m", 0.0, 30.0, "wave height H")
    #: Wave period [s].
    period: float = _f(9.0, "s", 0.0, 40.0, "wave period T_w", lo_open=True)
    #: Direction of travel [deg counter-clockwise from +x].
    direction: float = _f(0.0, "deg", -360.0, 360.0, "wave direction of travel")
    #: Duration of the cosine ramp that switches the wave on in time-domain runs [s].
    ramp_time: float = _f(27.0, "s", 0.0, 1e5, "wave ramp-up duration")


@dataclass(frozen=True)
class Wind:
    """Wind at 10 m; drives the surface current (Eq. 1)."""

    speed: float = _f(5.0, "m/s", 0.0, 80.0, "wind speed U_w at 10 m")
    direction: float = _f(0.0, "deg", -360.0, 360.0, "wind direction of travel")


@dataclass(frozen=True)
class Environment:
    """Sea state and current."""

    current: Current = field(default_factory=Current)
    wave: Wave = field(default_factory=Wave)
    wind: Wind = field(default_factory=Wind)
    #: Sea level above the still-water level the riser was spaced out at [m] (positive up:
    #: the vessel rises, the telescopic joint strokes out). The water depth is not changed.
    tide: float = _f(0.0, "m", -20.0, 20.0, "tide above the space-out sea level")


@dataclass(frozen=True)
class LeverArm:
    """A point on the vessel in the vessel frame (REP-103: x forward, y to port, z up) [m]."""

    x: float = _f(0.0, "m", -500.0, 500.0, "forward of the reference point")
    y: float = _f(0.0, "m", -500.0, 500.0, "to port of the reference point")
    z: float = _f(0.0, "m", -500.0, 500.0, "above the reference point")


@dataclass(frozen=True)
class Vessel:
    """Mean horizontal offset of the riser top from the well centre [m]."""

    offset_x: float = _f(0.0, "m", -1e4, 1e4, "mean vessel offset east")
    offset_y: float = _f(0.0, "m", -1e4, 1e4, "mean vessel offset north")
    #: Amplitude of the wave-frequency surge of the vessel along the wave direction [m].
    wave_motion_amplitude: float = _f(0.0, "m", 0.0, 50.0, "vessel first-order motion")
    #: Amplitude of the vessel's wave-frequency heave at the riser top [m]; the offline
    #: stroke check adds it to both the up- and the down-stroke (live: the measured heave).
    heave_amplitude: float = _f(0.0, "m", 0.0, 50.0, "vessel first-order heave amplitude")
    #: Fastest horizontal speed of the riser top the offset follower allows [m/s]
    #: (a drilling vessel on DP drifts or drives off at 0.5-2 m/s; see docs/model.md).
    max_speed: float = _f(2.5, "m/s", 0.0, 50.0, "vessel speed bound of the offset follower",
                          lo_open=True)
    #: Largest acceleration of the vessel's mean position [m/s^2] (thrusters and environment
    #: on a 50-100 kt hull give 0.01-0.05 m/s^2; see docs/model.md).
    max_acceleration: float = _f(0.1, "m/s^2", 0.0, 100.0,
                                 "drive-off acceleration bound of the offset follower",
                                 lo_open=True)
    #: Largest acceleration of the wave-frequency motion passed to the riser top [m/s^2].
    max_wave_acceleration: float = _f(2.0, "m/s^2", 0.0, 100.0,
                                      "wave-frequency acceleration bound of the follower")
    #: The riser top (rotary table centre) seen from the GNSS antenna, in the vessel frame
    #: (x forward, y to port, z up) [m]: turned by the heading and added to the antenna's
    #: position when the offset comes from ``vessel/fix`` (docs/ros_interface.md).
    antenna_to_riser: LeverArm = field(default_factory=LeverArm)
    #: The hull's horizontal drift (docs/operability.md, "Drift-off and drive-off"); project
    #: defaults for a 6th-generation drillship of about 100 000 t displacement (228 m x 42 m
    #: x 12 m), bow into the weather (the drift is along the hull, in surge).
    #: Displacement mass [kg].
    mass: float = _f(1.0e8, "kg", 0.0, 1e10, "hull displacement mass", lo_open=True)
    #: Added mass in surge [kg] (about 5 % of the mass for a ship-shaped hull).
    added_mass: float = _f(5.0e6, "kg", 0.0, 1e10, "surge added mass")
    #: Projected wind area [m^2] and wind force coefficient [-] (bow-on).
    wind_area: float = _f(2000.0, "m^2", 0.0, 1e6, "projected wind area (bow-on)")
    wind_coefficient: float = _f(0.8, "-", 0.0, 10.0, "wind force coefficient C_w")
    #: Reference area [m^2] (length x draught) and force coefficient [-] of the current
    #: on the hull (bow-on).
    current_area: float = _f(2736.0, "m^2", 0.0, 1e6, "current reference area L x T")
    current_coefficient: float = _f(0.04, "-", 0.0, 10.0, "current force coefficient C_c")
    #: Mean wave-drift force per squared wave height [N/m^2]: F = C_wd H^2.
    wave_drift_coefficient: float = _f(1.6e4, "N/m^2", 0.0, 1e8, "mean wave-drift C_wd")
    #: Total thrust of the thrusters at full power, used by a drive-off [N].
    max_thrust: float = _f(5.0e6, "N", 0.0, 1e9, "full thrust (drive-off)")


@dataclass(frozen=True)
class Well:
    """The well's WGS-84 position: the origin of the ``well`` frame for GNSS positions.

    Both 0 means "not set" (a node taking its offset from ``vessel/fix`` refuses to start).
    """

    latitude: float = _f(0.0, "deg", -90.0, 90.0, "well centre WGS-84 latitude (north +)")
    longitude: float = _f(0.0, "deg", -180.0, 180.0, "well centre WGS-84 longitude (east +)")

    @property
    def is_set(self) -> bool:
        """Whether a position was given (0, 0 stands for "not set")."""
        return not (self.latitude == 0.0 and self.longitude == 0.0)


@dataclass(frozen=True)
class Mesh:
    """Finite-element mesh of the riser span (both pipes share node levels)."""

    #: Target element length [m]; the span is split into ceil(L / element_length) elements.
    element_length: float = _f(10.0, "m", 0.01, 1e4, "target element length", lo_open=True)
    #: Element count; 0 means "from element_length".
    elements: int = _f(0, "-", 0, 100000, "number of elements (0: use element_length)")
    #: Element length at the flex joints as a fraction of the mean element length [-]
    #: (1: uniform mesh). The elements grow away from the joints by ``growth`` per metre.
    joint_element_fraction: float = _f(0.02, "-", 0.0, 1.0,
                                       "element length at the flex joints / mean element length",
                                       lo_open=True)
    #: Growth of the element length with distance from the nearest flex joint [m/m].
    growth: float = _f(0.15, "-", 0.0, 1.0, "element length growth per metre from the joints",
                       lo_open=True)


@dataclass(frozen=True)
class Time:
    """Time integration and analysis window."""

    #: Time step [s].
    step: float = _f(0.1, "s", 0.0, 100.0, "time step", lo_open=True)
    #: Simulated duration in wave periods [-] (paper: 100).
    duration_periods: float = _f(100.0, "-", 0.0, 1e6, "duration in wave periods",
                                 lo_open=True)
    #: Analysis window at the end of the run in wave periods [-] (paper: 20).
    window_periods: float = _f(20.0, "-", 0.0, 1e6, "analysis window in wave periods",
                               lo_open=True)
    #: HHT-alpha parameter (0 = Newmark average acceleration) [-].
    hht_alpha: float = _f(-0.3, "-", -1.0 / 3.0, 0.0, "HHT-alpha numerical damping")
    #: Newton convergence tolerance on the residual, relative to the load scale (the largest
    #: nodal hydrodynamic or contact load + 1 N) [-]. 1e-4 leaves 0.1-1 N per node, a
    #: displacement error of micrometres; docs/model.md "Newton tolerance" has the
    #: measurements against 1e-8.
    tolerance: float = _f(1e-4, "-", 0.0, 1.0, "Newton tolerance", lo_open=True)
    #: Maximum Newton iterations per step [-].
    max_iterations: int = _f(30, "-", 1, 1000, "maximum Newton iterations")
    #: Local error estimate per (sub)step that triggers finer substeps [m]; 0: fixed step.
    error_tolerance: float = _f(2e-3, "m", 0.0, 10.0, "adaptive substep error tolerance")
    #: The Newton iteration also ends when a correction is at most this fraction of
    #: ``error_tolerance`` and at most half the correction before it, so that what is left of
    #: the iteration's error is smaller still [-] (0, or a fixed step: the residual test
    #: alone); docs/model.md "Newton tolerance".
    newton_error_fraction: float = _f(0.02, "-", 0.0, 1.0, "Newton error, fraction of the "
                                      "error tolerance")
    #: Most substeps one step may be split into by the error control [-] (rounded down to a
    #: power of two; a failing substep may be halved up to four times more).
    max_substeps: int = _f(16, "-", 1, 1024, "maximum substeps per step")
    #: Start the time-domain run from the static equilibrium (else from rest, Eq. 10).
    start_from_static: bool = True


@dataclass(frozen=True)
class Damping:
    """Rayleigh structural damping C = a0 M + a1 K, from a ratio at two frequencies."""

    ratio: float = _f(0.005, "-", 0.0, 1.0, "structural damping ratio")
    frequency_low: float = _f(0.02, "Hz", 0.0, 100.0, "lower frequency of the ratio",
                              lo_open=True)
    frequency_high: float = _f(1.0, "Hz", 0.0, 100.0, "upper frequency of the ratio",
                               lo_open=True)


# ---- fatigue and VIV screening (used by assessments/fatigue.py and assessments/viv.py)
@dataclass(frozen=True)
class Fatigue:
    """Fatigue hot spots, S-N curves (DNV-RP-C203, see assessments/sn_curves.py) and alarm limits.

    Curve names: B1, C, D, E, F, F1, F3; environments: ``air``, ``seawater_cp``.
    SCFs and curves other than the riser's are project defaults, not a standard's values.
    """

    #: Design life of the riser system [years].
    design_life: float = _f(20.0, "years", 0.0, 1000.0, "design fatigue life", lo_open=True)
    #: Design fatigue factor: the predicted life must exceed design_life x this [-].
    safety_factor: float = _f(10.0, "-", 1.0, 100.0,
                              "design fatigue factor (API RP 2RD, DNV-ST-F201: 3-10)")
    #: Hot-spot points around the circumference of each pipe section [-].
    points: int = _f(8, "-", 8, 360, "hot-spot points around the circumference")
    #: Riser girth welds: curve, environment and stress concentration factor.
    riser_curve: str = "F1"
    riser_environment: str = "seawater_cp"
    riser_scf: float = _f(1.2, "-", 1.0, 10.0, "SCF of riser girth welds (misalignment)")
    #: Wellhead / lower flex joint region (stress from the lower flex joint moment).
    wellhead_curve: str = "E"
    wellhead_environment: str = "seawater_cp"
    wellhead_scf: float = _f(1.5, "-", 1.0, 10.0, "SCF of the wellhead / lower flex joint")
    #: Drillstring where it bends through the flex joints (in mud, no CP: 'air' curve).
    drillstring_curve: str = "B1"
    drillstring_environment: str = "air"
    drillstring_scf: float = _f(1.0, "-", 1.0, 10.0, "SCF of the drill pipe (tool joints)")
    #: Length of drillstring above the lower / below the upper flex joint with hot spots [m].
    drillstring_region: float = _f(50.0, "m", 0.0, INF, "drillstring hot-spot region per end")
    #: Length of one counting block of the live monitor [s] (bounded memory).
    block_length: float = _f(30.0, "s", 0.0, 3600.0, "live rainflow block length",
                             lo_open=True)
    #: Time over which the live damage rate is averaged [s].
    rate_window: float = _f(600.0, "s", 1.0, 86400.0, "live damage-rate averaging window")


@dataclass(frozen=True)
class Viv:
    """Vortex-induced vibration screening (assessments/viv.py): a screening, not SHEAR7."""

    #: Strouhal number St [-] (about 0.2 for a circular cylinder, subcritical Re).
    strouhal: float = _f(0.2, "-", 0.05, 0.5, "Strouhal number St")
    #: Lock-in band: |f_shedding / f_mode - 1| <= this [-] (0.2: reduced velocity 4.2-6.3).
    lock_in_band: float = _f(0.2, "-", 0.0, 1.0, "relative half-width of the lock-in band",
                             lo_open=True)
    #: A mode is likely excited when its power-in length is at least this fraction of L [-].
    min_power_in_fraction: float = _f(0.1, "-", 0.0, 1.0, "power-in fraction to flag a mode",
                                      lo_open=True)
    #: Screening cross-flow amplitude over the diameter A/D of an excited mode [-].
    amplitude_ratio: float = _f(0.5, "-", 0.0, 3.0, "screening amplitude A/D")
    #: Most modes computed to reach the highest shedding frequency [-].
    max_modes: int = _f(400, "-", 1, 5000, "largest number of modes screened")


@dataclass(frozen=True)
class Stroke:
    """Telescopic-joint and tensioner stroke (docs/operability.md, "Stroke").

    Both are at mid-stroke at the still-water, zero-offset position with the case's top
    tension, so each has half its total stroke either way.
    """

    #: Total stroke of the telescopic joint [m] (a 65 ft joint: 19.8 m).
    telescopic_joint: float = _f(19.812, "m", 0.0, 100.0, "telescopic joint total stroke",
                                 lo_open=True)
    #: Total stroke of the riser tensioners, as travel of the tension ring [m].
    tensioner: float = _f(19.812, "m", 0.0, 100.0, "tensioner total stroke", lo_open=True)
    #: Stroke kept in reserve at each end [m] (project default).
    margin: float = _f(0.5, "m", 0.0, 50.0, "stroke margin at each end")

    def __post_init__(self) -> None:
        half = 0.5 * min(self.telescopic_joint, self.tensioner)
        if not self.margin < half:
            raise ConfigError(
                f"stroke.margin = {self.margin:g} m must be below half the shorter stroke "
                f"({half:g} m)")


@dataclass(frozen=True)
class Stack:
    """BOP stack below the lower flex joint: LMRP on the lower BOP on the wellhead."""

    #: Lower flex joint to the LMRP connector [m] (the LMRP's height).
    lmrp_height: float = _f(5.0, "m", 0.0, 100.0, "LMRP height (flex joint to LMRP connector)")
    #: LMRP connector to the wellhead connector [m] (the lower BOP's height).
    bop_height: float = _f(10.0, "m", 0.0, 100.0, "lower BOP height (to the wellhead connector)")
    #: Masses in air [kg] (they load the wellhead axially; they add no bending moment to a
    #: vertical stack).
    lmrp_mass: float = _f(1.0e5, "kg", 0.0, 2e6, "LMRP mass in air")
    bop_mass: float = _f(2.0e5, "kg", 0.0, 2e6, "lower BOP mass in air")
    #: Width of the stack facing the current [m] and its drag coefficient [-].
    width: float = _f(5.0, "m", 0.0, 50.0, "stack width facing the current")
    drag_coefficient: float = _f(2.0, "-", 0.0, 5.0, "stack drag coefficient")
    #: Bending capacity of the wellhead [N m] and of the LMRP connector [N m].
    wellhead_capacity: float = _f(7.8e6, "N m", 0.0, 1e10, "wellhead bending capacity",
                                  lo_open=True)
    lmrp_connector_capacity: float = _f(7.8e6, "N m", 0.0, 1e10,
                                        "LMRP connector bending capacity", lo_open=True)


@dataclass(frozen=True)
class Case:
    """A complete drillstring-riser load case."""

    #: Sea depth: length of the riser from the wellhead to the sea surface [m].
    water_depth: float = _f(2000.0, "m", 1.0, 12000.0, "water depth L")
    #: Gravitational acceleration [m/s^2].
    gravity: float = _f(9.81, "m/s^2", 0.0, 100.0,
                       "gravitational acceleration (0: weightless, no waves)")
    #: A short name for outputs.
    name: str = "case"
    riser: Riser = field(default_factory=Riser)
    drillstring: Drillstring = field(default_factory=Drillstring)
    contact: Contact = field(default_factory=Contact)
    fluids: Fluids = field(default_factory=Fluids)
    environment: Environment = field(default_factory=Environment)
    vessel: Vessel = field(default_factory=Vessel)
    well: Well = field(default_factory=Well)
    mesh: Mesh = field(default_factory=Mesh)
    time: Time = field(default_factory=Time)
    damping: Damping = field(default_factory=Damping)
    fatigue: Fatigue = field(default_factory=Fatigue)
    viv: Viv = field(default_factory=Viv)
    stroke: Stroke = field(default_factory=Stroke)
    stack: Stack = field(default_factory=Stack)


T = TypeVar("T")


def _range_text(meta: Mapping[str, Any]) -> str:
    """The allowed interval, with the unit unless the value is dimensionless (unit "-")."""
    lo, hi = meta["lo"], meta["hi"]
    left = "(" if meta.get("lo_open") else "["
    unit = "" if meta["unit"] in ("", "-") else f" {meta['unit']}"
    return f"{left}{lo:g}, {hi:g}]{unit}"


def _clip(text: str, limit: int = 60) -> str:
    """``text`` cut to ``limit`` characters for an error message."""
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _shown(value: Any, limit: int = 60) -> str:
    """A value in an error message: numbers with at most 6 significant digits, other values
    cut to ``limit`` characters (a 1e308 or a 10 kB string never fills the terminal)."""
    if isinstance(value, float) or (isinstance(value, int) and not isinstance(value, bool)):
        try:
            return f"{float(value):.6g}"
        except OverflowError:
            return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def _convert(key: str, hint: Any, value: Any, meta: Mapping[str, Any] | None = None) -> Any:
    """Convert a plain value to the field's type, or raise ConfigError naming the key (and,
    for a NaN, the field's range ``meta``)."""
    if hint is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false"):
            return value.lower() == "true"
        raise ConfigError(f"{key}: expected true or false, got {_shown(value)}")
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ConfigError(f"{key}: expected an integer, got {_shown(value)}")
        try:
            fv = float(value)
        except (ValueError, OverflowError):
            raise ConfigError(f"{key}: expected an integer, got {_shown(value)}") from None
        if not math.isfinite(fv) or fv != int(fv):
            raise ConfigError(f"{key}: expected an integer, got {_shown(value)}")
        return int(fv)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise ConfigError(f"{key}: expected a number, got {_shown(value)}")
        try:
            fv = float(value)
        except (ValueError, OverflowError):
            raise ConfigError(f"{key}: expected a number, got {_shown(value)}") from None
        if math.isnan(fv):
            allowed = f" (allowed: {_range_text(meta)})" if meta else ""
            raise ConfigError(f"{key}: NaN is not allowed{allowed}")
        return fv
    if hint is str:
        return str(value)
    # the current profile table
    try:
        rows = tuple(tuple(float(c) for c in row) for row in value)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}: expected rows of numbers, got {_shown(value)}") from None
    for row in rows:
        if len(row) != 3 or not all(math.isfinite(c) for c in row):
            raise ConfigError(
                f"{key}: each row must be 3 finite numbers (depth_m, east_m_s, north_m_s), "
                f"got {row!r}")
    return rows


def from_dict(cls: type[T], data: Mapping[str, Any] | None, prefix: str = "") -> T:
    """Build dataclass ``cls`` from a nested mapping, validating every value.

    Raises
    ------
    ConfigError
        For an unknown key, a value of the wrong type, or a value out of range; the message
        names the dotted key, the value and the allowed range.
    """
    data = {} if data is None else data
    if not isinstance(data, Mapping):
        raise ConfigError(f"{prefix.rstrip('.') or 'case'}: expected a mapping, got "
                          f"{_shown(data)}")
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    unknown = sorted(set(data) - set(fields), key=str)
    if unknown:
        allowed = ", ".join(sorted(fields))
        raise ConfigError(f"unknown key {_clip(prefix + str(unknown[0]))} (allowed here: "
                          f"{allowed})")
    kwargs: dict[str, Any] = {}
    for name, value in data.items():
        key = prefix + name
        hint = hints[name]
        if dataclasses.is_dataclass(hint):
            kwargs[name] = from_dict(hint, value, key + ".")
            continue
        meta = fields[name].metadata
        v = _convert(key, hint, value, meta)
        if meta and isinstance(v, (int, float)) and not isinstance(v, bool):
            lo, hi = meta["lo"], meta["hi"]
            bad_lo = v <= lo if meta.get("lo_open") else v < lo
            if bad_lo or v > hi:
                raise ConfigError(f"{key} = {_shown(value)} is out of range {_range_text(meta)}")
        kwargs[name] = v
    obj = cls(**kwargs)
    return obj


#: Pipes whose top tension may be given as a ratio or in newtons (one or the other).
TENSION_PIPES = ("riser", "drillstring")


def case_to_dict(case: Any) -> dict[str, Any]:
    """Plain nested dict of a case (inverse of :func:`case_from_dict`)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(case):
        v = getattr(case, f.name)
        if dataclasses.is_dataclass(v):
            out[f.name] = case_to_dict(v)
        elif isinstance(v, tuple):
            out[f.name] = [list(r) for r in v]
        else:
            out[f.name] = v
    if isinstance(case, Pipe) and case.top_tension > 0:
        # the tension is given in newtons: the ratio is not part of the case
        out.pop("top_tension_ratio", None)
    return out


def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """Set ``data['a']['b'] = value`` for ``key = 'a.b'``, creating levels as needed."""
    parts = key.split(".")
    node = data
    for p in parts[:-1]:
        nxt = node.setdefault(p, {})
        if not isinstance(nxt, dict):
            raise ConfigError(f"{_clip(key)}: {_clip(p)} is a value, not a section")
        node = nxt
    node[parts[-1]] = value


def apply_overrides(data: dict[str, Any], overrides: Mapping[str, Any]) -> None:
    """Set dotted-key ``overrides`` in a case mapping, in place.

    An override of one top-tension form (``<pipe>.top_tension`` or
    ``<pipe>.top_tension_ratio``) replaces the mapping's other form, unless the overrides
    set both (which :func:`case_from_dict` then refuses).
    """
    for key, value in overrides.items():
        parts = key.split(".")
        if len(parts) == 2 and parts[0] in TENSION_PIPES and isinstance(data.get(parts[0]), dict):
            other = {"top_tension": "top_tension_ratio",
                     "top_tension_ratio": "top_tension"}.get(parts[1])
            if other is not None and f"{parts[0]}.{other}" not in overrides:
                data[parts[0]].pop(other, None)
        set_dotted(data, key, value)


def field_info(cls: type = Case, prefix: str = "") -> list[tuple[str, str, str, str]]:
    """Rows (dotted key, unit, range, description) of every numeric field, for docs and ROS."""
    rows = []
    hints = get_type_hints(cls)
    for f in dataclasses.fields(cls):
        hint = hints[f.name]
        if dataclasses.is_dataclass(hint):
            rows += field_info(hint, prefix + f.name + ".")
        elif f.metadata:
            rows.append((prefix + f.name, f.metadata["unit"], _range_text(f.metadata),
                         f.metadata["doc"]))
    return rows
