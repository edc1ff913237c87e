"""Joining a class: the address the students' devices reach, and its QR code.

`shared_host(bind)` is the host to put in the students' URL for a server bound to
`bind`: the bind address itself, unless it is a wildcard (0.0.0.0, ::), then this
machine's outward address (`outward_address`), else its host name. No packet
leaves the machine to find it: a UDP socket "connected" to a private address
only asks the kernel which local address its route would use.

`qr_svg(url)` is the URL as a QR code (segno), one inline `<svg>` with no size of
its own (the page sizes it), dark modules on white, the quiet zone included.
"""

from __future__ import annotations

import ipaddress
import socket

WILDCARDS = ("0.0.0.0", "::", "")
# Private addresses a UDP socket is "connected" to (nothing is sent): the kernel picks
# the local address of the interface its route goes out of.
_PROBES = (("10.255.255.255", socket.AF_INET), ("192.168.255.255", socket.AF_INET),
           ("fd00::1", socket.AF_INET6))  # fmt: skip
QR_BORDER = 4  # modules of white around the code (the standard quiet zone)


def outward_address(families=(socket.AF_INET, socket.AF_INET6)) -> str | None:
    """This machine's address on its network (not loopback) in one of `families`, or
    None when it has none."""
    for probe, family in _PROBES:
        if family not in families:
            continue
        try:
            with socket.socket(family, socket.SOCK_DGRAM) as s:
                s.connect((probe, 9))
                address = s.getsockname()[0]
        except OSError:
            continue
        if _reachable(address):
            return address
    try:
        infos = socket.getaddrinfo(socket.gethostname(), None, type=socket.SOCK_STREAM)
    except OSError:
        return None
    return next((str(i[4][0]) for i in infos
                 if i[0] in families and _reachable(str(i[4][0]))), None)  # fmt: skip


def _reachable(address: str) -> bool:
    try:
        ip = ipaddress.ip_address(address)
    except ValueError:
        return False
    return not (ip.is_loopback or ip.is_unspecified or ip.is_link_local)


def shared_host(bind: str) -> str:
    """The host of the students' URL for a server bound to `bind` (see the module)."""
    if bind not in WILDCARDS:
        return bind
    # 0.0.0.0 listens on IPv4 only: an IPv6 address would not reach it
    families = (socket.AF_INET, socket.AF_INET6) if bind == "::" else (socket.AF_INET,)
    return outward_address(families) or socket.gethostname()


def qr_code(url: str):
    """segno's QR code of `url` (error correction M: a projected code is read whole)."""
    import segno

    return segno.make(url, error="m")


def qr_svg(url: str) -> str:
    """`url` as one inline SVG QR code (segno's `svg_inline`): no size of its own (a
    viewBox of the modules; the page sizes it), the quiet zone included."""
    return qr_code(url).svg_inline(
        border=QR_BORDER, omitsize=True, svgclass="qr", lineclass=None, light="#fff"
    )
