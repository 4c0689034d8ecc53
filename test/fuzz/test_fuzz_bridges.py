"""Seeded fuzzing of the bridges' parsers: valid NMEA sentences and WITS frames, randomly
mutated (bytes flipped, dropped, inserted, lines cut, fields swapped, checksums recomputed over
damaged text), mixed with random bytes and megabyte lines, fed in random chunk sizes.

Whatever arrives: no exception escapes, every line is accepted, unused or counted under a
reason, the line buffer never holds more than its bound, and every accepted value is finite
and within its physical range. The seeds are fixed so a failure reproduces.
"""

from __future__ import annotations

import math
import random

import pytest

from drillriser_ros.io import nmea, rig_feed, wits

#: Seeds of the runs (each run: ROUNDS rounds of a mutated message and noise).
SEEDS = (1, 2, 3)
ROUNDS = 4000
#: Reception time of the runs: 2026-03-01 12:00 UTC [s].
T0 = 1772366400.0


def mutate(rng: random.Random, data: bytes) -> bytes:
    """One random mutation of ``data``."""
    kind = rng.randrange(10)
    b = bytearray(data)
    if kind == 0 and b:  # flip a byte
        i = rng.randrange(len(b))
        b[i] = rng.randrange(256)
    elif kind == 1 and b:  # drop a byte
        del b[rng.randrange(len(b))]
    elif kind == 2:  # insert a byte
        b.insert(rng.randrange(len(b) + 1), rng.randrange(256))
    elif kind == 3 and b:  # cut the line (truncation)
        b = b[:rng.randrange(len(b))]
    elif kind == 4:  # damage a field, then recompute a valid checksum over it
        text = data.decode("ascii", "replace").strip()
        if text.startswith("$") and "*" in text:
            body = text[1:text.rfind("*")]
            fields = body.split(",")
            j = rng.randrange(len(fields))
            fields[j] = rng.choice(["", "-1", "999999", "1e308", "nan", "inf", "-0",
                                    "12.3.4", "N", "x" * rng.randrange(1, 50),
                                    str(rng.uniform(-1e6, 1e6))])
            body = ",".join(fields)
            if body.isascii():
                b = bytearray(rig_feed.sentence(body).encode())
    elif kind == 5:  # random bytes
        b = bytearray(rng.randbytes(rng.randrange(1, 200)))
    elif kind == 6:  # a huge line
        b = bytearray(b"$GP" + b"9" * rng.choice([1000, 5000, 1 << 20]) + b"\r\n")
    elif kind == 7:  # line ends lost: two lines run together
        b = bytearray(data.replace(b"\r\n", b"", 1) + data)
    # 8, 9: unchanged
    return bytes(b)


def valid_nmea(rng: random.Random, t: float) -> bytes:
    tod = t % 86400.0 + rng.uniform(-10.0, 10.0)
    lat, lon = rng.uniform(-89.9, 89.9), rng.uniform(-179.9, 179.9)
    talker = rng.choice(["GP", "GL", "GA", "GB", "BD", "GN", "GQ"])
    kind = rng.randrange(6)
    if kind == 0:
        s = rig_feed.gga(lat, lon, tod, quality=rng.choice([0, 1, 2, 4, 5, 6]),
                         hdop=rng.uniform(0.5, 20.0), talker=talker)
    elif kind == 1:
        s = rig_feed.gns(lat, lon, tod, mode="".join(rng.choice("NADRFE") for _ in range(4)))
    elif kind == 2:
        s = rig_feed.hdt(rng.uniform(0.0, 360.0), talker=rng.choice(["HE", "HC", "GP", "IN"]))
    elif kind == 3:
        s = rig_feed.vtg(rng.uniform(0.0, 360.0), rng.uniform(0.0, 10.0))
    elif kind == 4:
        s = rig_feed.sentence("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W")
    else:
        s = rig_feed.sentence(f"PXYZ,{rng.randrange(1000)}")
    return s.encode()


def chunks(rng: random.Random, data: bytes):
    i = 0
    while i < len(data):
        n = rng.choice([1, 7, 64, 1500, 1 << 16])
        yield data[i:i + n]
        i += n


def check_fix(rec: nmea.Fix) -> None:
    if rec.has_fix:
        assert -90.0 <= rec.latitude <= 90.0 and -180.0 <= rec.longitude <= 180.0
    for v in (rec.latitude, rec.longitude, rec.altitude, rec.hdop):
        assert math.isnan(v) or math.isfinite(v)
    if math.isfinite(rec.hdop):
        assert 0.0 <= rec.hdop <= 100.0
    assert 0 <= rec.satellites <= 255 and rec.quality in nmea.FIX_QUALITIES
    assert math.isfinite(rec.stamp)


@pytest.mark.parametrize("seed", SEEDS)
def test_fuzz_nmea(seed):
    rng = random.Random(seed)
    reader = nmea.NmeaReader()
    buf = nmea.LineBuffer()
    accepted = 0
    for k in range(ROUNDS):
        t = T0 + 0.1 * k
        data = mutate(rng, valid_nmea(rng, t))
        if rng.random() < 0.5:  # as a datagram (UDP) or as a stream (serial)
            lines = list(buf.feed_datagram(data))
        else:
            lines = [line for c in chunks(rng, data) for line in buf.feed(c)]
        assert len(buf._buf) <= buf.max_line
        for line in lines:
            rec = reader.parse(line, t)
            if rec is None:
                continue
            accepted += 1
            if isinstance(rec, nmea.Fix):
                check_fix(rec)
            elif isinstance(rec, nmea.Heading):
                assert 0.0 <= rec.heading_deg < 360.0 and -math.pi < rec.yaw <= math.pi
            else:
                assert math.isnan(rec.course_deg) or 0.0 <= rec.course_deg < 360.0
                assert math.isnan(rec.speed) or 0.0 <= rec.speed <= nmea.MAX_SPEED_M_S
    reader.dropped_too_long(buf.too_long)
    c = reader.counts
    assert c.total() == c.lines  # every line accounted for, exactly once
    assert sum(c.accepted.values()) == accepted
    assert set(c.rejected) <= set(nmea.REJECT_REASONS)
    # the mutations hit every kind of damage, and valid sentences still got through
    assert accepted > ROUNDS // 10
    for reason in ("too_long", "not_ascii", "bad_checksum", "no_checksum", "malformed"):
        assert c.rejected[reason] > 0, reason
    print(f"fuzz nmea seed {seed}: {c.lines} lines, accepted {dict(c.accepted)}, unused "
          f"{sum(c.unused.values())}, rejected {dict(c.rejected)}, events {dict(c.events)}")


def valid_frame(rng: random.Random, mapping: wits.WitsMapping) -> bytes:
    items = {}
    for item in mapping.items.values():
        if rng.random() < 0.8:
            lo, hi = item.minimum, item.maximum
            items[item.code] = rng.uniform(lo, hi) / item.factor
    if rng.random() < 0.3:
        items[rng.choice(["0108", "0110", "0121", "0199", "0801"])] = rng.uniform(0, 5000)
    return rig_feed.wits_frame(items).encode()


@pytest.mark.parametrize("seed", SEEDS)
def test_fuzz_wits(seed):
    rng = random.Random(seed)
    mapping = wits.default_mapping(rng.choice(["metric", "imperial"]))
    ranges = {i.name: (i.minimum, i.maximum) for i in mapping.items.values()}
    reader = wits.WitsReader(mapping)
    buf = nmea.LineBuffer(wits.MAX_LINE_BYTES)
    published = 0
    for k in range(ROUNDS):
        t = 1000.0 + 0.5 * k
        frame = valid_frame(rng, mapping)
        lines = frame.split(b"\r\n")
        j = rng.randrange(len(lines))
        lines[j] = mutate(rng, lines[j])
        if rng.random() < 0.1:
            del lines[-2]  # the frame loses its end
        data = b"\r\n".join(lines)
        for c in chunks(rng, data):
            for line in buf.feed(c):
                values = reader.parse(line, t)
                assert len(buf._buf) <= buf.max_line
                if values is None:
                    continue
                for name, v in values.items():
                    lo, hi = ranges[name]
                    assert math.isfinite(v) and lo <= v <= hi, (name, v)
                    published += 1
        if rng.random() < 0.02:
            reader.reset()  # the peer went away mid-frame
            buf.reset()
    reader.dropped_too_long(buf.too_long)
    c = reader.counts
    assert c.total() == c.lines
    assert set(c.rejected) <= set(wits.REASONS)
    assert sum(c.items.values()) == published
    assert c.frames > ROUNDS // 2 and c.unterminated_frames > 0
    for reason in ("unknown_item", "malformed_item", "outside_frame"):
        assert c.rejected[reason] > 0, reason
    print(f"fuzz wits seed {seed}: {c.lines} lines, {c.frames} frames, "
          f"{c.unterminated_frames} without end, values {published}, "
          f"rejected {dict(c.rejected)}")
