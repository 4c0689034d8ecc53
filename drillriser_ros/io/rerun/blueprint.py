"""Entity paths and the default Rerun layout of the twin's recording.

The layout (sent with every recording, so the viewer opens on it with nothing to arrange):

* left: the 3D view in the ``well`` frame, lateral deflection exaggerated, with a second tab
  showing the true-scale shape;
* middle: depth profiles (deflection, bending moment, von Mises stress) over the text log of
  alarms and input problems;
* right: time series (flex-joint angles with the API RP 16Q limits, utilisation, top
  tensions, maximum contact force, real-time factor).

Entity paths are named constants here so the sink, the tests and the docs share one spelling.
``rerun`` is imported inside :func:`default_blueprint` only.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from .watch_circle import watch_circle_view

if TYPE_CHECKING:  # pragma: no cover - typing only
    import rerun.blueprint as rrb

#: Timeline of the model time [s] (a Rerun duration timeline).
TIMELINE = "sim_time"

# ---------------------------------------------------------------- 3D view (frame ``well``)
WELL = "well"
#: Centre lines in display coordinates (lateral exaggerated), one segment per element,
#: coloured by von Mises utilisation.
RISER = "well/riser"
DRILLSTRING = "well/drillstring"
#: Contact points between drillstring and riser, radius proportional to the contact force.
CONTACT = "well/contact"
VESSEL = "well/vessel"
BOP = "well/bop"
CURRENT = "well/current"
WAVE = "well/wave"
SEA_SURFACE = "well/sea_surface"
MUDLINE = "well/mudline"
#: Centre lines at true scale (one strip per pipe, positions in metres in the well frame).
TRUE_SCALE = "well/true_scale"
TRUE_RISER = "well/true_scale/riser"
TRUE_DRILLSTRING = "well/true_scale/drillstring"

# ---------------------------------------------------------------- depth profiles (2D views)
PROFILES = "profiles"
#: Profile name -> (title, unit shown on the axis).
PROFILE_TITLES = {
    "deflection": ("deflection", "m"),
    "moment": ("moment", "kN m"),
    "von_mises": ("stress", "MPa"),  # von Mises (its legend says so): a title that fits
}

# ---------------------------------------------------------------- time series
TIMESERIES = "timeseries"
FLEX_JOINT = "timeseries/flex_joint_deg"
UTILISATION = "timeseries/utilisation"
TENSION = "timeseries/top_tension_kN"
#: Largest contact force per length [kN/m] and the contact alarm's limit.
CONTACT_MAX = "timeseries/contact_kN_per_m"
PERFORMANCE = "timeseries/real_time_factor"
#: Measured flex-joint angles beside the model's [deg], and the fitted surface current
#: beside the twin's [m/s] (io/rerun/measured.py).
MEASURED = "timeseries/measured_flex_joint_deg"
CURRENT_ESTIMATE = "timeseries/surface_current_m_s"

# ---------------------------------------------------------------- text log
LOG = "log"
ALARMS = "log/alarms"
INPUTS = "log/inputs"
SINK_LOG = "log/sink"


def profile_path(name: str, part: str | None = None) -> str:
    """Entity path of profile ``name`` (a key of :data:`PROFILE_TITLES`), or one of its parts."""
    base = f"{PROFILES}/{name}"
    return base if part is None else f"{base}/{part}"


def default_blueprint(water_depth: float, lateral_exaggeration: float,
                      profile_width: float,
                      eye: tuple[tuple[float, float, float], tuple[float, float, float]]
                      | None = None) -> rrb.Blueprint:
    """The twin's layout: 3D view, depth profiles, time series and log.

    Parameters
    ----------
    water_depth
        Riser length L [m]: sets the 3D camera and the 2D view bounds.
    lateral_exaggeration
        Factor applied to lateral positions in the 3D view [-] (shown in the view name).
    profile_width
        Width of a depth-profile panel in its own units [m of depth-axis units]; see
        :class:`drillriser_ros.io.rerun.frame.FrameLogger`.
    eye
        (camera position, look target) of the 3D views in display coordinates [m]; None
        lets the viewer fit the camera to the first data.
    """
    import rerun.blueprint as rrb  # rerun is optional

    L = float(water_depth)
    ex = f"{lateral_exaggeration:g}"
    if eye is None:
        eye3d = rrb.EyeControls3D(eye_up=(0.0, 0.0, 1.0))
    else:
        eye3d = rrb.EyeControls3D(position=eye[0], look_target=eye[1], eye_up=(0.0, 0.0, 1.0))
    view3d = rrb.Spatial3DView(
        origin=WELL, name=f"3D well frame: lateral x{ex}, vertical true scale",
        contents=[f"+ /{WELL}/**", f"- /{TRUE_SCALE}/**"], eye_controls=eye3d,
        line_grid=rrb.LineGrid3D(visible=False))
    view_true = rrb.Spatial3DView(
        origin=WELL, name="3D well frame: true scale",
        contents=[f"+ /{TRUE_SCALE}/**", f"+ /{SEA_SURFACE}", f"+ /{MUDLINE}", f"+ /{BOP}"],
        line_grid=rrb.LineGrid3D(visible=False))
    w = float(profile_width)
    bounds = rrb.VisualBounds2D(x_range=(-0.32 * w, 1.12 * w), y_range=(-0.09 * L, 1.16 * L))
    profiles = [rrb.Spatial2DView(origin=profile_path(name), name=f"{title} [{unit}]",
                                  visual_bounds=bounds)
                for name, (title, unit) in PROFILE_TITLES.items()]
    legend = rrb.PlotLegend(corner="LeftTop")
    hidden = rrb.PlotLegend(visible=False)
    series: list[Any] = [
        rrb.TimeSeriesView(origin=FLEX_JOINT, name="flex joints [deg]", plot_legend=legend),
        rrb.TimeSeriesView(origin=UTILISATION, name="von Mises / allowable [-]",
                           plot_legend=legend),
        rrb.TimeSeriesView(origin=TENSION, name="top tension [kN]", plot_legend=legend),
        # contact in a tall, full-width row: the plot labels decades only (0, 10, 20 ...), so a
        # short one showed a single tick; the real-time factor in the tab beside it
        rrb.Tabs(
            rrb.TimeSeriesView(origin=CONTACT_MAX, name="contact [kN/m]", plot_legend=hidden),
            rrb.TimeSeriesView(origin=PERFORMANCE, name="real time [x]", plot_legend=hidden),
            rrb.TimeSeriesView(origin=MEASURED, name="measured vs model [deg]",
                               plot_legend=legend),
            rrb.TimeSeriesView(origin=CURRENT_ESTIMATE, name="current fitted vs model [m/s]",
                               plot_legend=legend),
            active_tab=0),
    ]
    layout = rrb.Horizontal(
        rrb.Tabs(view3d, view_true, watch_circle_view(), active_tab=0),
        rrb.Vertical(rrb.Horizontal(*profiles),
                     rrb.TextLogView(origin=LOG, name="alarms and input problems"),
                     row_shares=[2.6, 1.0]),
        rrb.Vertical(*series, row_shares=[1.3, 0.85, 0.8, 1.55]),
        column_shares=[1.35, 1.75, 1.3],
    )
    return rrb.Blueprint(layout, rrb.BlueprintPanel(state="collapsed"),
                         rrb.SelectionPanel(state="collapsed"),
                         rrb.TimePanel(state="collapsed", timeline=TIMELINE,
                                       play_state="following"),
                         auto_views=False)
