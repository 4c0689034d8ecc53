"""VIV power-in regions on the riser in Rerun (rerun-sdk imported lazily).

:func:`power_in_strips` is pure numpy (the riser pieces inside each best-ranked excited
mode's lock-in band, in display coordinates); :func:`log_power_in` logs them to a recording
stream under :data:`VIV_POWER_IN` (one child per mode, labelled with mode, frequency and
power-in fraction), and :func:`write_viv_rrd` writes a small .rrd of a screening: the riser
at its static shape, the power-in regions and the current profile.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # pragma: no cover - typing only
    from ...assessments.viv import VivScreening

#: Entity of the power-in regions (children ``mode_<k>``), in the ``well`` frame.
VIV_POWER_IN = "well/viv_power_in"
#: Entity of the riser centre line and the current arrows in :func:`write_viv_rrd`.
VIV_RISER = "well/riser"
VIV_CURRENT = "well/current"
#: Colours of the power-in regions of the first, second, third ranked modes (RGB).
MODE_COLORS = ((220, 40, 40), (240, 140, 20), (200, 60, 200))


def power_in_strips(screening: VivScreening, position: NDArray, exaggeration: float = 1.0,
                    top: int = 3) -> list[tuple[int, str, list[NDArray]]]:
    """(screened index, label, strips [k, 3]) of the ``top`` best-ranked excited modes.

    A strip is a run of consecutive nodes inside the mode's lock-in band, in display
    coordinates (lateral ``position`` [n, 2] m times ``exaggeration``, height z [m]).
    """
    s = screening
    pos = np.asarray(position, float)
    out = []
    for j in s.excited_order[:top]:
        inside = np.asarray(s.power_in_nodes[j], bool)
        strips = []
        k = 0
        while k < inside.size:
            if not inside[k]:
                k += 1
                continue
            e = k
            while e + 1 < inside.size and inside[e + 1]:
                e += 1
            lo, hi = max(k - 1, 0) if e == k else k, e  # a lone node: draw to a neighbour
            if hi == lo:
                hi = min(lo + 1, inside.size - 1)
            idx = np.arange(lo, hi + 1)
            strips.append(np.c_[exaggeration * pos[idx], s.z[idx]])
            k = e + 1
        label = (f"mode {int(s.mode_index[j]) + 1}: {s.frequency[j]:.3f} Hz, power-in "
                 f"{100 * s.power_in_fraction[j]:.0f} %")
        out.append((int(j), label, strips))
    return out


def log_power_in(rec: Any, screening: VivScreening, position: NDArray,
                 exaggeration: float = 1.0, top: int = 3) -> int:
    """Log the power-in regions to recording ``rec``; returns the number of modes drawn.

    Modes no longer excited are cleared (an empty strip list per old child).
    """
    import rerun as rr  # rerun is optional

    drawn = 0
    pieces = power_in_strips(screening, position, exaggeration, top)
    for rank, (_, label, strips) in enumerate(pieces):
        color = MODE_COLORS[rank % len(MODE_COLORS)]
        rec.log(f"{VIV_POWER_IN}/mode_{rank + 1}",
                rr.LineStrips3D(strips, colors=[color] * len(strips),
                                radii=rr.Radius.ui_points(9.0 - 2.0 * rank),
                                labels=[label] * len(strips)))
        drawn += 1
    for rank in range(drawn, top):
        rec.log(f"{VIV_POWER_IN}/mode_{rank + 1}", rr.LineStrips3D([]))
    return drawn


def write_viv_rrd(path: str | Path, screening: VivScreening, position: NDArray,
                  current: NDArray, exaggeration: float = 10.0) -> Path:
    """A .rrd of one screening: riser (static shape), power-in regions, current arrows."""
    import rerun as rr  # rerun is optional

    p = Path(path)
    rec = rr.RecordingStream("drillriser_viv")
    rec.save(str(p))
    s = screening
    pos = np.asarray(position, float)
    rec.log(VIV_RISER, rr.LineStrips3D([np.c_[exaggeration * pos, s.z]],
                                       colors=[(60, 120, 200)], labels=["riser"]),
            static=True)
    cur = np.asarray(current, float)
    every = max(1, s.z.size // 20)
    scale = 0.05 * float(s.z.max() - s.z.min()) / max(float(np.hypot(*cur.T).max()), 1e-9)
    rec.log(VIV_CURRENT, rr.Arrows3D(
        origins=np.c_[exaggeration * pos[::every], s.z[::every]],
        vectors=np.c_[scale * cur[::every], np.zeros(cur[::every].shape[0])],
        colors=[(0, 180, 200)]), static=True)
    log_power_in(rec, s, pos, exaggeration)
    rec.flush()
    if hasattr(rec, "disconnect"):
        rec.disconnect()
    return p
