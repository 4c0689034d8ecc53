"""What a rig's systems send, written from values: NMEA 0183 sentences with their checksums
(GNSS receiver, gyro compass) and WITS level 0 frames (drilling data acquisition).

Used by the tests and the demo feed to drive ``drillriser nmea-bridge`` and
``drillriser wits-bridge`` as a rig would; pure functions, no I/O.

    gga(59.0, 2.5, utc_seconds=43200.0)   # '$GPGGA,120000.00,5900.00000,N,...*hh\\r\\n'
    hdt(274.1)                             # '$HEHDT,274.10,T*hh\\r\\n'
    wits_frame({"0114": 180.5, "0120": 120.0})  # '&&\\r\\n0114180.5\\r\\n0120120\\r\\n!!\\r\\n'
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from .nmea import KNOT_M_S, checksum
from .wits import WitsMapping, default_mapping


def sentence(body: str) -> str:
    """``$body*hh\\r\\n`` with its checksum (XOR of the bytes of ``body``)."""
    return f"${body}*{checksum(body)}\r\n"


def _hhmmss(utc_seconds: float) -> str:
    t = utc_seconds % 86400.0
    h, rem = divmod(t, 3600.0)
    m, s = divmod(rem, 60.0)
    return f"{int(h):02d}{int(m):02d}{s:05.2f}"


def _lat(lat: float) -> str:
    a = abs(lat)
    d = int(a)
    return f"{d:02d}{(a - d) * 60.0:08.5f},{'N' if lat >= 0 else 'S'}"


def _lon(lon: float) -> str:
    a = abs(lon)
    d = int(a)
    return f"{d:03d}{(a - d) * 60.0:08.5f},{'E' if lon >= 0 else 'W'}"


def gga(lat: float, lon: float, utc_seconds: float, quality: int = 1, satellites: int = 12,
        hdop: float = 0.9, altitude: float = 20.0, geoid_separation: float = 40.0,
        talker: str = "GP") -> str:
    """A GGA sentence: position [deg], UTC time of day [s], fix quality, HDOP, altitude above
    mean sea level and geoid separation [m]. ``quality=0`` leaves the position empty."""
    pos = f"{_lat(lat)},{_lon(lon)}" if quality else ",,,"
    return sentence(f"{talker}GGA,{_hhmmss(utc_seconds)},{pos},{quality:d},{satellites:02d},"
                    f"{hdop:.1f},{altitude:.1f},M,{geoid_separation:.1f},M,,")


def gns(lat: float, lon: float, utc_seconds: float, mode: str = "AAAN", satellites: int = 20,
        hdop: float = 0.7, altitude: float = 20.0, geoid_separation: float = 40.0,
        talker: str = "GN") -> str:
    """A GNS sentence; ``mode`` has one character per constellation (GPS, GLONASS, Galileo,
    BeiDou, ...): A autonomous, D differential, R RTK fixed, F RTK float, N none."""
    return sentence(f"{talker}GNS,{_hhmmss(utc_seconds)},{_lat(lat)},{_lon(lon)},{mode},"
                    f"{satellites:02d},{hdop:.1f},{altitude:.1f},{geoid_separation:.1f},,,V")


def hdt(heading_deg: float, talker: str = "HE") -> str:
    """An HDT sentence: true heading [deg clockwise from north]."""
    return sentence(f"{talker}HDT,{heading_deg % 360.0:.2f},T")


def vtg(course_deg: float, speed_m_s: float, talker: str = "GP") -> str:
    """A VTG sentence: course over ground [deg true] and speed [m/s] (knots and km/h)."""
    return sentence(f"{talker}VTG,{course_deg % 360.0:.1f},T,,M,{speed_m_s / KNOT_M_S:.2f},N,"
                    f"{speed_m_s * 3.6:.2f},K,A")


def gnss_epoch(lat: float, lon: float, heading_deg: float, utc_seconds: float,
               course_deg: float = 0.0, speed_m_s: float = 0.0, quality: int = 1) -> str:
    """The sentences of one receiver epoch: GGA, HDT and VTG."""
    return gga(lat, lon, utc_seconds, quality=quality) + hdt(heading_deg) \
        + vtg(course_deg, speed_m_s)


def _value_text(x: float) -> str:
    if not math.isfinite(x):
        raise ValueError(f"WITS value {x} is not finite")
    return f"{x:.6g}"


def wits_frame(items: Mapping[str, float]) -> str:
    """A WITS 0 frame of ``{"RRII": value}`` items (values in the rig's units)."""
    lines = ["&&"]
    for code, value in items.items():
        if len(code) != 4 or not code.isdigit():
            raise ValueError(f"WITS code {code!r} is not four digits")
        lines.append(f"{code}{_value_text(float(value))}")
    lines.append("!!")
    return "\r\n".join(lines) + "\r\n"


def wits_frame_si(values: Mapping[str, float], mapping: WitsMapping | None = None) -> str:
    """A WITS 0 frame of ``{name: SI value}`` (``hook_load`` [N], ``rotary_speed`` [rpm],
    ``mud_density`` [kg/m^3], ...) in the units and codes of ``mapping``."""
    m = mapping or default_mapping()
    by_name = m.by_name()
    return wits_frame({by_name[n].code: v / by_name[n].factor for n, v in values.items()})
