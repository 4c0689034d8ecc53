"""NMEA 0183 from GNSS receivers and gyro compasses: bytes in, typed records out (no ROS).

:class:`LineBuffer` cuts a byte stream (serial, TCP) or datagrams (UDP) into lines with a
bounded buffer; :class:`NmeaReader` parses each line with pynmea2, checksums required, and
returns a :class:`Fix` (``GGA`` / ``GNS``), :class:`Heading` (``HDT``) or :class:`Course`
(``VTG``), or None. Every line ends up in exactly one count of :class:`NmeaCounts`:
``accepted`` (by sentence type), ``unused`` (valid sentences the twin does not use: RMC, GSA,
GSV, ZDA, proprietary ``$P...``) or ``rejected`` (by reason). Events on accepted records
(fix lost, heading jump, implausible or out-of-order time) are counted in ``events``.

    reader = NmeaReader()
    for line in buffer.feed(data):
        rec = reader.parse(line, received=time.time())

Conventions: latitude and longitude in WGS-84 degrees (north and east positive); heading in
degrees clockwise from true north; ENU yaw (REP-103) = 90 deg - heading, in radians, wrapped to
(-pi, pi]. Speeds in m/s.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass, field

import pynmea2

#: Longest line kept [bytes]. NMEA 0183 allows 82 characters including ``$`` and CR LF; some
#: receivers exceed it a little (long proprietary sentences), so 1 KiB is a wide margin, and
#: the buffer never holds more than this.
MAX_LINE_BYTES = 1024

#: Fix quality (GGA field 6) -> name. NMEA 0183 v4.11 (0 invalid, 1 GPS SPS, 2 DGPS/SBAS,
#: 3 PPS, 4 RTK fixed, 5 RTK float, 6 estimated (dead reckoning), 7 manual, 8 simulation);
#: 9 is used by some receivers for WAAS/SBAS.
FIX_QUALITIES = {0: "invalid", 1: "gps", 2: "dgps", 3: "pps", 4: "rtk_fixed", 5: "rtk_float",
                 6: "estimated", 7: "manual", 8: "simulation", 9: "sbas"}
#: Fix qualities that are a measured position (the others publish STATUS_NO_FIX).
MEASURED_QUALITIES = (1, 2, 3, 4, 5, 9)

#: GNS mode indicator character -> the GGA fix quality it corresponds to (NMEA 0183 v4.11:
#: N no fix, A autonomous, D differential, P precise, R RTK fixed, F RTK float, E estimated,
#: M manual, S simulator).
GNS_MODE_QUALITY = {"N": 0, "A": 1, "D": 2, "P": 1, "R": 4, "F": 5, "E": 6, "M": 7, "S": 8}
#: Constellation of each character of the GNS mode indicator, in order (NMEA 0183 v4.11).
GNS_MODE_SYSTEMS = ("gps", "glonass", "galileo", "beidou", "qzss", "navic")

#: Talker ID -> the constellations a position from it uses. GN: several (a GGA does not say
#: which; a GNS says it in its mode indicator). QZSS augments GPS; NavIC has no bit in
#: sensor_msgs/NavSatStatus.
TALKER_SYSTEMS: dict[str, tuple[str, ...]] = {
    "GP": ("gps",), "GL": ("glonass",), "GA": ("galileo",), "GB": ("beidou",),
    "BD": ("beidou",), "GQ": ("qzss",), "GI": ("navic",),
    "GN": ("gps", "glonass", "galileo", "beidou"),
}

#: Sentence types the twin uses.
USED_TYPES = ("GGA", "GNS", "HDT", "VTG")

#: Largest difference between a sentence's UTC time of day and the reception time for the
#: sentence's time to be kept [s]. Receivers output a fix within a fraction of a second of its
#: epoch; more than this means the receiver's clock or ours is wrong.
MAX_TIME_SKEW_S = 5.0

#: Fastest heading change taken as real [deg/s]. A drilling vessel on DP turns well under
#: 1 deg/s (its thrusters hold the heading against the weather); a faster change between two
#: sentences is counted as a heading jump (still published: the node decides).
MAX_TURN_RATE_DEG_S = 10.0
#: Heading change always accepted between two sentences [deg] (compass resolution, noise).
HEADING_JUMP_MARGIN_DEG = 1.0

#: Speed over ground above which a VTG is rejected [m/s] (50 kn: far above any rig's transit
#: speed; a larger value is a corrupted field).
MAX_SPEED_M_S = 25.7

#: Knot in m/s (exact: 1852 m per hour, NIST SP 811).
KNOT_M_S = 1852.0 / 3600.0

#: Rejection reasons, in report order.
REJECT_REASONS = ("too_long", "not_ascii", "not_nmea", "no_checksum", "bad_checksum",
                  "malformed", "out_of_range")
#: Events on accepted records, in report order.
EVENTS = ("no_fix", "heading_jump", "implausible_time", "out_of_order")


@dataclass(frozen=True)
class Fix:
    """A position from ``GGA`` or ``GNS``."""

    talker: str
    sentence: str
    #: WGS-84 latitude, north positive [deg] (NaN without a fix).
    latitude: float
    #: WGS-84 longitude, east positive [deg] (NaN without a fix).
    longitude: float
    #: Antenna altitude above the WGS-84 ellipsoid [m] (MSL altitude + geoid separation;
    #: NaN when the sentence gives neither).
    altitude: float
    #: GGA fix quality (0 invalid ... 8 simulation, see :data:`FIX_QUALITIES`).
    quality: int
    satellites: int
    #: Horizontal dilution of precision [-] (NaN when absent).
    hdop: float
    #: Constellations used (names of :data:`GNS_MODE_SYSTEMS`).
    systems: tuple[str, ...]
    #: The sentence's UTC time of day [s since midnight], or None when absent.
    utc_seconds: float | None
    #: Time the fix stands for [s, same clock as ``received``]: the sentence's UTC time on the
    #: reception's date when it lies within :data:`MAX_TIME_SKEW_S` of the reception and is
    #: not older than the previous fix's, else the reception time.
    stamp: float
    #: Whether :attr:`stamp` is the sentence's own time.
    time_kept: bool

    @property
    def has_fix(self) -> bool:
        """A measured position (not invalid, estimated, manual or simulated)."""
        return self.quality in MEASURED_QUALITIES and math.isfinite(self.latitude) \
            and math.isfinite(self.longitude)


@dataclass(frozen=True)
class Heading:
    """A true heading from ``HDT``."""

    talker: str
    #: Heading clockwise from true north, in [0, 360) [deg].
    heading_deg: float
    #: Reception time [s].
    stamp: float

    @property
    def yaw(self) -> float:
        """ENU yaw (counter-clockwise from east, REP-103) [rad], in (-pi, pi]."""
        return enu_yaw(self.heading_deg)


@dataclass(frozen=True)
class Course:
    """Course and speed over ground from ``VTG``."""

    talker: str
    #: Course over ground clockwise from true north [deg] (NaN when absent).
    course_deg: float
    #: Speed over ground [m/s] (NaN when absent).
    speed: float
    stamp: float


Record = Fix | Heading | Course


@dataclass
class NmeaCounts:
    """What became of every line: accepted by type, unused by type, rejected by reason."""

    lines: int = 0
    accepted: Counter = field(default_factory=Counter)
    unused: Counter = field(default_factory=Counter)
    rejected: Counter = field(default_factory=Counter)
    events: Counter = field(default_factory=Counter)

    def total(self) -> int:
        """Lines accounted for (equals :attr:`lines`)."""
        return sum(self.accepted.values()) + sum(self.unused.values()) \
            + sum(self.rejected.values())

    def as_pairs(self) -> list[tuple[str, str]]:
        """(key, value) pairs for a diagnostic status."""
        kv = [("lines", str(self.lines))]
        kv += [(f"accepted.{t}", str(self.accepted[t])) for t in USED_TYPES]
        kv += [(f"rejected.{r}", str(self.rejected[r])) for r in REJECT_REASONS]
        kv += [(f"unused.{t}", str(n)) for t, n in sorted(self.unused.items())]
        kv += [(f"events.{e}", str(self.events[e])) for e in EVENTS]
        return kv


# ------------------------------------------------------------------ framing
class LineBuffer:
    """Cuts bytes into lines (LF or CR LF), holding at most ``max_line`` bytes.

    A line longer than ``max_line`` is dropped whole (up to its line end) and counted in
    :attr:`too_long`; memory stays bounded whatever arrives.
    """

    def __init__(self, max_line: int = MAX_LINE_BYTES) -> None:
        self.max_line = int(max_line)
        self._buf = bytearray()
        self._discarding = False
        #: Lines dropped for their length.
        self.too_long = 0

    def feed(self, data: bytes) -> Iterator[bytes]:
        """The complete lines in ``data`` (with what was buffered), without line ends."""
        start = 0
        n = len(data)
        while start < n:
            nl = data.find(b"\n", start)
            end = n if nl < 0 else nl
            piece = data[start:end]
            if self._discarding:
                pass
            elif len(self._buf) + len(piece) > self.max_line:
                self._buf.clear()
                self._discarding = True
                self.too_long += 1
            else:
                self._buf += piece
            if nl < 0:
                break
            start = nl + 1
            if self._discarding:
                self._discarding = False
                continue
            line = bytes(self._buf).rstrip(b"\r")
            self._buf.clear()
            yield line

    def feed_datagram(self, data: bytes) -> Iterator[bytes]:
        """Lines of one datagram: its end also ends a line (UDP carries whole sentences)."""
        yield from self.feed(data)
        yield from self.flush()

    def flush(self) -> Iterator[bytes]:
        """The buffered partial line, if any (end of a datagram or of a connection)."""
        if self._buf and not self._discarding:
            line = bytes(self._buf).rstrip(b"\r")
            self._buf.clear()
            yield line
        self._buf.clear()
        self._discarding = False

    def reset(self) -> None:
        """Forget a partial line (after a reconnection)."""
        self._buf.clear()
        self._discarding = False


# ------------------------------------------------------------------ helpers
def checksum(body: str) -> str:
    """NMEA checksum of the text between ``$`` and ``*``: XOR of its bytes, two hex digits."""
    x = 0
    for b in body.encode("ascii"):
        x ^= b
    return f"{x:02X}"


def enu_yaw(heading_deg: float) -> float:
    """ENU yaw [rad] in (-pi, pi] of a true heading [deg, clockwise from north] (REP-103)."""
    yaw = math.radians(90.0 - heading_deg)
    yaw = math.atan2(math.sin(yaw), math.cos(yaw))
    return math.pi if yaw == -math.pi else yaw


def heading_difference(a_deg: float, b_deg: float) -> float:
    """Smallest signed difference ``b - a`` of two headings [deg], in [-180, 180)."""
    return (b_deg - a_deg + 180.0) % 360.0 - 180.0


def sentence_stamp(utc_seconds: float, received: float) -> tuple[float, float]:
    """(the sentence's UTC time on the reception's date [s], its difference to ``received``).

    ``received`` is seconds since the Unix epoch (UTC). The date is the one that puts the
    time of day nearest the reception (a fix sent just before midnight and received just after
    belongs to the previous day).
    """
    day = math.floor(received / 86400.0) * 86400.0
    t = day + utc_seconds
    diff = (t - received + 43200.0) % 86400.0 - 43200.0
    return received + diff, diff


class _Reject(Exception):
    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


def _float(value: object, name: str) -> float:
    """A field as a finite float, NaN when empty; malformed or infinite text rejects."""
    if value is None or value == "":
        return math.nan
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise _Reject("malformed") from None
    if not math.isfinite(x):
        raise _Reject("malformed")
    return x


def _int(value: object) -> int:
    if value is None or value == "":
        return 0
    try:
        return int(str(value).strip())
    except ValueError:
        raise _Reject("malformed") from None


def _degrees(value: str, hemi: str, lat: bool) -> float:
    """``ddmm.mmmm`` / ``dddmm.mmmm`` with N/S or E/W to signed degrees (NaN when empty)."""
    if not value:
        return math.nan
    x = _float(value, "position")
    if x < 0 or hemi not in (("N", "S") if lat else ("E", "W")):
        raise _Reject("malformed")
    deg = math.floor(x / 100.0)
    minutes = x - 100.0 * deg
    if minutes >= 60.0:
        raise _Reject("out_of_range")
    d = deg + minutes / 60.0
    if d > (90.0 if lat else 180.0):
        raise _Reject("out_of_range")
    return -d if hemi in ("S", "W") else d


def _utc_seconds(text: str) -> float | None:
    """``hhmmss.ss`` to seconds since midnight (None when empty)."""
    if not text:
        return None
    if len(text) < 6 or not text[:6].isdigit():
        raise _Reject("malformed")
    h, m = int(text[0:2]), int(text[2:4])
    s = _float(text[4:], "time")
    if h > 23 or m > 59 or not 0.0 <= s < 61.0:  # 60.x: a leap second
        raise _Reject("out_of_range")
    return 3600.0 * h + 60.0 * m + s


# ------------------------------------------------------------------ the reader
@dataclass
class NmeaReader:
    """Parses NMEA lines into records, counting what it rejects and why (never raises)."""

    counts: NmeaCounts = field(default_factory=NmeaCounts)
    #: See :data:`MAX_TIME_SKEW_S`.
    max_time_skew: float = MAX_TIME_SKEW_S
    #: See :data:`MAX_TURN_RATE_DEG_S`.
    max_turn_rate: float = MAX_TURN_RATE_DEG_S
    _last_heading: tuple[float, float] | None = None
    _last_fix_stamp: float | None = None

    def dropped_too_long(self, n: int = 1) -> None:
        """Count ``n`` lines the :class:`LineBuffer` dropped for their length."""
        self.counts.lines += n
        self.counts.rejected["too_long"] += n

    def parse(self, line: bytes | str, received: float) -> Record | None:
        """The record of one line received at ``received`` [s since the Unix epoch, UTC], or
        None (unused or rejected: counted)."""
        self.counts.lines += 1
        try:
            rec = self._parse(line, received)
        except _Reject as exc:
            self.counts.rejected[exc.reason] += 1
            return None
        except Exception:  # noqa: BLE001 - pynmea2 raises many types on odd fields
            self.counts.rejected["malformed"] += 1
            return None
        return rec

    def _parse(self, line: bytes | str, received: float) -> Record | None:
        if isinstance(line, str):
            try:
                line = line.encode("ascii")
            except UnicodeEncodeError:
                raise _Reject("not_ascii") from None
        if len(line) > MAX_LINE_BYTES:
            raise _Reject("too_long")
        line = line.strip(b"\r\n \t")
        if any(b < 0x20 or b > 0x7E for b in line):
            raise _Reject("not_ascii")
        text = line.decode("ascii")
        if not text.startswith(("$", "!")) or len(text) < 6:
            raise _Reject("not_nmea")
        star = text.rfind("*")
        if star < 0:
            raise _Reject("no_checksum")
        given = text[star + 1:]
        if len(given) != 2 or checksum(text[1:star]) != given.upper():
            raise _Reject("bad_checksum")
        if text[1] == "P":  # proprietary: $P + manufacturer code
            self.counts.unused["proprietary"] += 1
            return None
        address = text[1:star].split(",", 1)[0]
        if len(address) != 5 or not address.isalnum():
            raise _Reject("not_nmea")
        talker, kind = address[:2], address[2:]
        if kind not in USED_TYPES:
            self.counts.unused[kind] += 1
            return None
        try:
            msg = pynmea2.parse(text, check=True)
        except pynmea2.ChecksumError:  # pragma: no cover - checked above
            raise _Reject("bad_checksum") from None
        except (pynmea2.ParseError, ValueError, TypeError, AttributeError):
            raise _Reject("malformed") from None
        if kind in ("GGA", "GNS"):
            rec: Record = self._fix(msg, talker, kind, received)
        elif kind == "HDT":
            rec = self._heading(msg, talker, received)
        else:
            rec = self._course(msg, talker, received)
        self.counts.accepted[kind] += 1
        return rec

    # -------------------------------------------------------------- sentence types
    def _fix(self, msg: pynmea2.NMEASentence, talker: str, kind: str, received: float) -> Fix:
        d = msg.data
        if kind == "GGA":
            if len(d) < 11:
                raise _Reject("malformed")
            quality = _int(d[5])
            systems = TALKER_SYSTEMS.get(talker, ())
            hdop_text, alt_text, sep_text = d[7], d[8], d[10]
        else:
            if len(d) < 10:
                raise _Reject("malformed")
            mode = d[5].strip().upper()
            if not mode or any(c not in GNS_MODE_QUALITY for c in mode):
                raise _Reject("malformed")
            qualities = [GNS_MODE_QUALITY[c] for c in mode]
            measured = [q for q in qualities if q in MEASURED_QUALITIES]
            quality = max(measured, key=_quality_rank) if measured else max(qualities)
            if len(mode) > 1 or talker == "GN":
                systems = tuple(GNS_MODE_SYSTEMS[i] for i, c in enumerate(mode[:6])
                                if GNS_MODE_QUALITY[c] in MEASURED_QUALITIES)
            else:
                systems = TALKER_SYSTEMS.get(talker, ())
            hdop_text, alt_text, sep_text = d[7], d[8], d[9]
        if quality not in FIX_QUALITIES:
            raise _Reject("out_of_range")
        lat = _degrees(d[1], d[2], lat=True)
        lon = _degrees(d[3], d[4], lat=False)
        satellites = _int(d[6])
        hdop = _float(hdop_text, "hdop")
        alt = _float(alt_text, "altitude")
        sep = _float(sep_text, "geoid separation")
        if not 0 <= satellites <= 255 or (math.isfinite(hdop) and not 0.0 <= hdop <= 100.0):
            raise _Reject("out_of_range")
        if math.isfinite(alt) and not -1000.0 <= alt <= 20000.0:
            raise _Reject("out_of_range")
        if math.isfinite(sep) and not -200.0 <= sep <= 200.0:  # the geoid is within +-110 m
            raise _Reject("out_of_range")
        altitude = alt + (sep if math.isfinite(sep) else 0.0)
        utc = _utc_seconds(d[0])
        stamp, kept = received, False
        if utc is not None:
            t, diff = sentence_stamp(utc, received)
            if abs(diff) > self.max_time_skew:
                self.counts.events["implausible_time"] += 1
            elif self._last_fix_stamp is not None and t < self._last_fix_stamp:
                self.counts.events["out_of_order"] += 1
            else:
                stamp, kept = t, True
                self._last_fix_stamp = t
        fix = Fix(talker, kind, lat, lon, altitude, quality, satellites, hdop, systems, utc,
                  stamp, kept)
        if not fix.has_fix:
            self.counts.events["no_fix"] += 1
        return fix

    def _heading(self, msg: pynmea2.NMEASentence, talker: str, received: float) -> Heading:
        d = msg.data
        if len(d) < 2 or d[1].strip().upper() != "T":
            raise _Reject("malformed")
        h = _float(d[0], "heading")
        if not math.isfinite(h):
            raise _Reject("malformed")
        if not 0.0 <= h <= 360.0:
            raise _Reject("out_of_range")
        h = h % 360.0
        if self._last_heading is not None:
            t0, h0 = self._last_heading
            allowed = HEADING_JUMP_MARGIN_DEG + self.max_turn_rate * max(0.0, received - t0)
            if abs(heading_difference(h0, h)) > allowed:
                self.counts.events["heading_jump"] += 1
        self._last_heading = (received, h)
        return Heading(talker, h, received)

    def _course(self, msg: pynmea2.NMEASentence, talker: str, received: float) -> Course:
        d = msg.data
        if len(d) < 8:
            raise _Reject("malformed")
        course = _float(d[0], "course")
        kmh = _float(d[6], "speed")
        kn = _float(d[4], "speed")
        speed = kmh / 3.6 if math.isfinite(kmh) else kn * KNOT_M_S
        if math.isfinite(course) and not 0.0 <= course <= 360.0:
            raise _Reject("out_of_range")
        if math.isfinite(speed) and not 0.0 <= speed <= MAX_SPEED_M_S:
            raise _Reject("out_of_range")
        return Course(talker, course % 360.0 if math.isfinite(course) else course, speed,
                      received)


def _quality_rank(q: int) -> int:
    """Order of fix qualities from worst to best (RTK fixed best)."""
    return {0: 0, 6: 1, 7: 1, 8: 1, 1: 2, 3: 2, 9: 3, 2: 3, 5: 4, 4: 5}.get(q, 0)


def utc_seconds_of(t: float) -> float:
    """UTC time of day [s since midnight] of a Unix time [s]."""
    return t % 86400.0  # Unix time has no leap seconds: every day is 86400 s
