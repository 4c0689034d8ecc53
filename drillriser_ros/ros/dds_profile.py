"""The shipped loopback-only Fast DDS profile and a check of where a process's DDS sockets
are bound (stdlib only: no rclpy import, usable before ``rclpy.init``).

:data:`LOOPBACK_PROFILE` (``config/dds/loopback_only.xml``) allows one UDPv4 transport on
127.0.0.1 plus shared memory, with unicast discovery to 127.0.0.1. The Makefile selects it
for ``make test``, ``make demo`` and CI; ``test/conftest.py`` does the same for a bare
``pytest``. :func:`loopback_environment` is that selection; :func:`udp_sockets` reads the
UDP sockets a process holds from ``/proc`` (what the socket test and
``docs/deployment.md`` use to show nothing listens on a network interface).
"""

from __future__ import annotations

import ipaddress
import os
import xml.etree.ElementTree as ET
from collections.abc import MutableMapping
from dataclasses import dataclass
from pathlib import Path

#: The shipped profile (source tree; installed under share/drillriser_ros/config/dds).
LOOPBACK_PROFILE = Path(__file__).resolve().parents[2] / "config" / "dds" / "loopback_only.xml"
#: Environment variables naming a Fast DDS XML profile file (2.x reads the first, 3.x both).
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")
_NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"


def profile_problem(path: Path = LOOPBACK_PROFILE) -> str | None:
    """Why ``path`` is not a loopback-only profile (None: it is one).

    Checked: it parses; the default participant disables the built-in transports; every
    UDP transport it uses allows 127.0.0.1 and nothing else; every locator is 127.0.0.1.
    """
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        return f"{path}: {exc}"
    parts = [p for p in root.iter(f"{_NS}participant") if p.get("is_default_profile") == "true"]
    if len(parts) != 1:
        return f"{path}: expected one default participant profile, found {len(parts)}"
    rtps = parts[0].find(f"{_NS}rtps")
    if rtps is None or (rtps.findtext(f"{_NS}useBuiltinTransports") or "").strip() != "false":
        return f"{path}: the default participant must set useBuiltinTransports false"
    used = {(t.text or "").strip() for t in rtps.iter(f"{_NS}transport_id")}
    descriptors = {(d.findtext(f"{_NS}transport_id") or "").strip(): d
                   for d in root.iter(f"{_NS}transport_descriptor")}
    for tid in used:
        d = descriptors.get(tid)
        if d is None:
            return f"{path}: transport {tid!r} is used but not described"
        kind = (d.findtext(f"{_NS}type") or "").strip()
        if kind == "SHM":
            continue
        if kind != "UDPv4":
            return f"{path}: transport {tid!r} of type {kind!r} (only UDPv4 and SHM allowed)"
        allowed = [(a.text or "").strip() for a in d.iter(f"{_NS}address")]
        if allowed != ["127.0.0.1"]:
            return f"{path}: transport {tid!r} allows {allowed} (must be ['127.0.0.1'])"
    for loc in rtps.iter(f"{_NS}udpv4"):
        if (loc.findtext(f"{_NS}address") or "").strip() != "127.0.0.1":
            return f"{path}: a locator is not on 127.0.0.1"
    return None


def loopback_environment(env: MutableMapping[str, str] = os.environ,
                         profile: Path = LOOPBACK_PROFILE) -> str:
    """Select the loopback profile in ``env`` (never a user's); returns the discovery range set.

    A user's profile variables and static peers are removed; with a valid ``profile`` both
    profile variables point at it. ``ROS_AUTOMATIC_DISCOVERY_RANGE`` is always ``LOCALHOST``
    (this project's rule for tests, CI and the demo): discovery stays on this host whatever
    happens to the profile. The profile then keeps every *receiving* locator on 127.0.0.1;
    rmw_fastrtps's LOCALHOST mode still opens two ephemeral sending sockets (on 0.0.0.0 and on
    the host's address) that send only to the loopback peers (docs/deployment.md).
    """
    env.pop("ROS_STATIC_PEERS", None)
    for var in PROFILE_VARIABLES:
        env.pop(var, None)
    if profile_problem(profile) is None:
        for var in PROFILE_VARIABLES:
            env[var] = str(profile)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return "LOCALHOST"


def rtps_ports(domain: int, participants: int = 32) -> set[int]:
    """The RTPS well-known ports of ``domain`` (multicast and unicast, metatraffic and user
    data, participant ids 0..participants-1): PB 7400, DG 250, PG 2, d0 0, d1 10, d2 1,
    d3 11 of the RTPS 2.x specification's defaults."""
    base = 7400 + 250 * domain
    out = {base, base + 1}
    for pid in range(participants):
        out |= {base + 10 + 2 * pid, base + 11 + 2 * pid}
    return out


@dataclass(frozen=True)
class UdpSocket:
    """One UDP socket of a process: local address and port, and IP version."""

    address: str
    port: int
    family: str

    @property
    def loopback(self) -> bool:
        """Bound to a loopback address (127.0.0.0/8 or ::1)."""
        ip = ipaddress.ip_address(self.address)
        if isinstance(ip, ipaddress.IPv6Address) and ip.ipv4_mapped is not None:
            ip = ip.ipv4_mapped
        return ip.is_loopback


def _ipv4(hexaddr: str) -> str:
    return str(ipaddress.IPv4Address(bytes.fromhex(hexaddr)[::-1]))


def _ipv6(hexaddr: str) -> str:
    raw = bytes.fromhex(hexaddr)
    return str(ipaddress.IPv6Address(b"".join(raw[i:i + 4][::-1] for i in range(0, 16, 4))))


def udp_sockets(pid: int | str = "self") -> list[UdpSocket]:
    """The UDP sockets (IPv4 and IPv6) process ``pid`` holds, from ``/proc`` (Linux).

    Matches the socket inodes of ``/proc/<pid>/fd`` against ``/proc/<pid>/net/udp`` and
    ``udp6``.
    """
    inodes = set()
    fd_dir = Path(f"/proc/{pid}/fd")
    for fd in fd_dir.iterdir():
        try:
            target = os.readlink(fd)
        except OSError:  # closed meanwhile
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = []
    for family, name, conv in (("udp", "udp", _ipv4), ("udp6", "udp6", _ipv6)):
        path = Path(f"/proc/{pid}/net/{name}")
        if not path.exists():
            continue
        for line in path.read_text().splitlines()[1:]:
            f = line.split()
            if len(f) > 9 and f[9] in inodes:
                addr, port = f[1].split(":")
                out.append(UdpSocket(conv(addr), int(port, 16), family))
    return out
