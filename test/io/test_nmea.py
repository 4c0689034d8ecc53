"""NMEA 0183 parsing: sentences written here with their checksums computed here (a plain XOR,
independent of pynmea2 and of drillriser_ros.io.nmea.checksum), one test per sentence type and
talker, and the conversion to NavSatFix / Imu."""

from __future__ import annotations

import math
from functools import reduce

import pytest

from drillriser_ros.io import nmea, rig_feed

#: A reception time (2026-03-01 12:00:00 UTC) [s since the Unix epoch].
T0 = 1772366400.0
NOON = 43200.0


def with_checksum(body: str) -> str:
    """``$body*hh`` with hh = XOR of the bytes of body, written out independently."""
    x = reduce(lambda a, b: a ^ b, body.encode("ascii"), 0)
    return f"${body}*{x:02X}"


def parse(line: str, received: float = T0, reader: nmea.NmeaReader | None = None):
    r = reader or nmea.NmeaReader()
    return r.parse(line, received), r


def test_checksum_matches_a_published_example():
    # the GGA example of the NMEA reference pages (gpsd's "NMEA Revealed"): checksum 47
    s = "GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"
    assert with_checksum(s).endswith("*47")
    assert nmea.checksum(s) == "47"
    assert rig_feed.sentence(s) == with_checksum(s) + "\r\n"


@pytest.mark.parametrize("talker, systems", [
    ("GP", ("gps",)), ("GL", ("glonass",)), ("GA", ("galileo",)), ("GB", ("beidou",)),
    ("BD", ("beidou",)), ("GQ", ("qzss",)), ("GN", ("gps", "glonass", "galileo", "beidou")),
])
def test_gga_every_constellation(talker, systems):
    line = with_checksum(f"{talker}GGA,120000.00,4807.0380,N,01131.0000,W,1,08,0.9,545.4,M,"
                         f"46.9,M,,")
    fix, r = parse(line, T0 + 0.3)
    assert isinstance(fix, nmea.Fix)
    assert fix.latitude == pytest.approx(48 + 7.038 / 60, abs=1e-12)
    assert fix.longitude == pytest.approx(-(11 + 31.0 / 60), abs=1e-12)
    assert fix.altitude == pytest.approx(545.4 + 46.9)  # MSL + geoid separation: ellipsoid
    assert (fix.quality, fix.satellites, fix.hdop) == (1, 8, 0.9)
    assert fix.systems == systems and fix.talker == talker
    assert fix.time_kept and fix.stamp == pytest.approx(T0)  # the sentence's own UTC time
    assert r.counts.accepted == {"GGA": 1} and not r.counts.rejected


@pytest.mark.parametrize("quality, has_fix", [(0, False), (1, True), (2, True), (4, True),
                                             (5, True), (6, False), (8, False)])
def test_gga_fix_qualities(quality, has_fix):
    pos = "4807.038,N,01131.000,E" if quality else ",,,"
    fix, r = parse(with_checksum(f"GPGGA,120000,{pos},{quality},08,0.9,545.4,M,46.9,M,,"))
    assert fix.quality == quality and fix.has_fix == has_fix
    assert r.counts.events["no_fix"] == (0 if has_fix else 1)
    if not quality:
        assert math.isnan(fix.latitude) and math.isnan(fix.longitude)


def test_gns_mode_indicator_gives_quality_and_constellations():
    line = with_checksum("GNGNS,120000.00,4332.69262,S,17235.48549,E,RANN,13,0.9,25.63,"
                         "11.24,,,V")
    fix, _ = parse(line)
    assert fix.sentence == "GNS" and fix.quality == 4  # R: RTK fixed, the best of the modes
    assert fix.systems == ("gps", "glonass")
    assert fix.latitude == pytest.approx(-(43 + 32.69262 / 60))
    assert fix.altitude == pytest.approx(25.63 + 11.24)
    fix, _ = parse(with_checksum("GNGNS,120000.00,4332.69262,S,17235.48549,E,NNNN,0,,,,,,V"))
    assert not fix.has_fix


@pytest.mark.parametrize("heading, yaw_deg", [(0.0, 90.0), (90.0, 0.0), (180.0, -90.0),
                                              (270.0, 180.0), (45.0, 45.0), (359.5, 90.5)])
def test_hdt_heading_to_enu_yaw(heading, yaw_deg):
    rec, r = parse(with_checksum(f"HEHDT,{heading:.2f},T"))
    assert isinstance(rec, nmea.Heading) and rec.heading_deg == pytest.approx(heading)
    assert math.degrees(rec.yaw) == pytest.approx(yaw_deg)
    assert r.counts.accepted == {"HDT": 1}


@pytest.mark.parametrize("talker", ["HE", "HC", "GP", "GN", "IN"])
def test_hdt_any_talker(talker):
    rec, _ = parse(with_checksum(f"{talker}HDT,12.5,T"))
    assert rec.talker == talker and rec.heading_deg == 12.5


def test_vtg_course_and_speed():
    rec, _ = parse(with_checksum("GPVTG,054.7,T,034.4,M,005.5,N,010.2,K,A"))
    assert isinstance(rec, nmea.Course)
    assert rec.course_deg == pytest.approx(54.7)
    assert rec.speed == pytest.approx(10.2 / 3.6)
    rec, _ = parse(with_checksum("GPVTG,054.7,T,,M,005.5,N,,K,A"))  # knots only
    assert rec.speed == pytest.approx(5.5 * 1852 / 3600)


@pytest.mark.parametrize("line, reason", [
    ("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,", "no_checksum"),
    ("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*48", "bad_checksum"),
    ("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*4", "bad_checksum"),
    ("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47", "not_nmea"),
    ("$GPGGA,123519,48\x0007.038,N*47", "not_ascii"),
    ("$GPGGA,123519,4807.03", "no_checksum"),  # truncated
    ("$" + "A" * 2000 + "*00", "too_long"),
    (with_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,54x.4,M,46.9,M,,"),
     "malformed"),
    (with_checksum("GPGGA,123519,9107.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
     "out_of_range"),
    (with_checksum("GPGGA,123519,4807.038,Q,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
     "malformed"),
    (with_checksum("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"[:30]),
     "malformed"),
    (with_checksum("HEHDT,361.0,T"), "out_of_range"),
    (with_checksum("HEHDT,nan,T"), "malformed"),
    (with_checksum("HEHDT,12.0,M"), "malformed"),
    (with_checksum("GPVTG,054.7,T,,M,500.0,N,,K,A"), "out_of_range"),
    (with_checksum("GPGGA,250000,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"),
     "out_of_range"),
])
def test_bad_lines_are_rejected_with_their_reason(line, reason):
    rec, r = parse(line)
    assert rec is None
    assert r.counts.rejected == {reason: 1}
    assert r.counts.total() == r.counts.lines == 1


@pytest.mark.parametrize("body, kind", [
    ("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W", "RMC"),
    ("GPGSA,A,3,04,05,,09,12,,,24,,,,,2.5,1.3,2.1", "GSA"),
    ("GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00", "GSV"),
    ("GPZDA,201530.00,04,07,2002,00,00", "ZDA"),
    ("PGRME,15.0,M,45.0,M,25.0,M", "proprietary"),
    ("PASHR,085335.000,224.19,T,-01.26,+00.83,+00.00,0.101,0.113,0.267,1,0", "proprietary"),
])
def test_sentences_not_used_are_counted_not_errors(body, kind):
    rec, r = parse(with_checksum(body))
    assert rec is None and r.counts.unused == {kind: 1} and not r.counts.rejected


def test_time_kept_when_plausible_counted_otherwise():
    r = nmea.NmeaReader()
    line = with_checksum("GPGGA,120001.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,")
    fix = r.parse(line, T0 + 2.0)
    assert fix.time_kept and fix.stamp == pytest.approx(T0 + 1.5)
    fix = r.parse(line.replace("120001.50", "120101.50").replace(
        line[-2:], with_checksum("GPGGA,120101.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,"
                                 "46.9,M,,")[-2:]), T0 + 2.5)
    assert not fix.time_kept and fix.stamp == T0 + 2.5  # 59 s in the future
    assert r.counts.events["implausible_time"] == 1
    older = with_checksum("GPGGA,120000.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,")
    fix = r.parse(older, T0 + 3.0)
    assert not fix.time_kept and r.counts.events["out_of_order"] == 1
    assert r.counts.accepted == {"GGA": 3}


def test_time_across_midnight():
    line = with_checksum("GPGGA,235959.50,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,")
    fix, _ = parse(line, T0 + NOON + 0.2)  # received 00:00:00.2 the next day
    assert fix.time_kept and fix.stamp == pytest.approx(T0 + NOON - 0.5)


def test_heading_jump_is_counted_and_still_returned():
    r = nmea.NmeaReader()
    assert r.parse(with_checksum("HEHDT,10.0,T"), T0).heading_deg == 10.0
    assert r.parse(with_checksum("HEHDT,10.5,T"), T0 + 0.1) is not None
    assert r.parse(with_checksum("HEHDT,355.0,T"), T0 + 1.1) is not None  # -15.5 deg in 1 s
    rec = r.parse(with_checksum("HEHDT,190.0,T"), T0 + 1.2)
    assert rec.heading_deg == 190.0
    assert r.counts.events["heading_jump"] == 2
    assert r.counts.accepted["HDT"] == 4


def test_line_buffer_bounds_and_datagrams():
    b = nmea.LineBuffer(max_line=100)
    assert list(b.feed(b"$GPHDT,1*00\r\n$GPH")) == [b"$GPHDT,1*00"]
    assert list(b.feed(b"DT,2*00\n")) == [b"$GPHDT,2*00"]
    big = b"x" * 1_000_000
    assert list(b.feed(big)) == [] and len(b._buf) == 0
    assert list(b.feed(big + b"\n$A\n")) == [b"$A"]
    assert b.too_long == 1
    assert list(b.feed_datagram(b"$A*00\r\n$B*00")) == [b"$A*00", b"$B*00"]
    assert list(b.feed(b"\n")) == [b""]


def test_rig_feed_sentences_parse_back():
    r = nmea.NmeaReader()
    t = T0 + 0.25
    text = rig_feed.gnss_epoch(-33.8569, 151.2153, 123.4, t % 86400.0, 200.0, 1.5) + \
        rig_feed.gns(60.1, -5.2, t % 86400.0, mode="RRAN")
    recs = [r.parse(line, t) for line in nmea.LineBuffer().feed(text.encode())]
    fix, head, course, gns = recs
    assert fix.latitude == pytest.approx(-33.8569, abs=1e-7)
    assert fix.longitude == pytest.approx(151.2153, abs=1e-7)
    assert head.heading_deg == pytest.approx(123.4)
    assert course.course_deg == pytest.approx(200.0) and course.speed == pytest.approx(1.5,
                                                                                     abs=0.01)
    assert gns.quality == 4 and gns.systems == ("gps", "glonass", "galileo")
    assert fix.time_kept and gns.time_kept
    assert not r.counts.rejected and r.counts.total() == 4


def test_navsatfix_and_imu_conversions():
    from sensor_msgs.msg import NavSatFix, NavSatStatus

    from drillriser_ros.messages import rig

    fix, _ = parse(with_checksum("GNGGA,120000,4807.038,N,01131.000,E,2,08,1.5,545.4,M,46.9,"
                                 "M,,"))
    msg = rig.navsat_fix(fix, rig.stamp_msg(T0 + 0.25))
    assert msg.status.status == NavSatStatus.STATUS_SBAS_FIX
    assert msg.status.service == (NavSatStatus.SERVICE_GPS | NavSatStatus.SERVICE_GLONASS
                                  | NavSatStatus.SERVICE_GALILEO
                                  | NavSatStatus.SERVICE_COMPASS)
    sigma = 1.5 * rig.DEFAULT_UERE[2]
    assert msg.position_covariance[0] == pytest.approx(sigma ** 2)
    assert msg.position_covariance[4] == pytest.approx(sigma ** 2)
    assert msg.position_covariance[8] == pytest.approx((2 * sigma) ** 2)
    assert msg.position_covariance_type == NavSatFix.COVARIANCE_TYPE_APPROXIMATED
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (int(T0), 250_000_000)
    for q, status in ((0, NavSatStatus.STATUS_NO_FIX), (1, NavSatStatus.STATUS_FIX),
                      (4, NavSatStatus.STATUS_GBAS_FIX), (5, NavSatStatus.STATUS_GBAS_FIX)):
        pos = "4807.038,N,01131.000,E" if q else ",,,"
        f, _ = parse(with_checksum(f"GPGGA,120000,{pos},{q},08,0.9,545.4,M,46.9,M,,"))
        m = rig.navsat_fix(f, rig.stamp_msg(T0))
        assert m.status.status == status
        assert m.status.service == NavSatStatus.SERVICE_GPS
        if not q:
            assert m.position_covariance_type == NavSatFix.COVARIANCE_TYPE_UNKNOWN
    head, _ = parse(with_checksum("HEHDT,300.0,T"))
    imu = rig.heading_imu(head, rig.stamp_msg(T0))
    assert math.degrees(rig.yaw_of(imu)) == pytest.approx(90.0 - 300.0 + 360.0)
    assert imu.orientation_covariance[8] == pytest.approx(math.radians(0.75) ** 2)
    assert imu.angular_velocity_covariance[0] == -1.0
    assert imu.linear_acceleration_covariance[0] == -1.0
    n = math.sqrt(imu.orientation.z ** 2 + imu.orientation.w ** 2)
    assert n == pytest.approx(1.0)
