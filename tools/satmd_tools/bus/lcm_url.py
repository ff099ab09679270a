"""An LCM provider URL checked before liblcm sees it (the rules of hostio's lcm_url.h).

liblcm blocks for good on some URLs (udpm port 0) and connects anywhere for others, so
`./satmd set --lcm-url` refuses what it cannot use, as satmd-ctrl, rig-emu and
satmd-logger do."""

from __future__ import annotations

import ipaddress
import re

_OPTS = "ttl=0..255, recv_buf_size=1..2147483647, transmit_only=true|false"


def _port(url, p):
    if not re.fullmatch(r"\d{1,10}", p) or not 1 <= int(p) <= 65535:
        return f"--lcm-url '{url}': port '{p[:20]}'; allowed: a number in 1 .. 65535"
    return None


def _option(url, o):
    k, _, v = o.partition("=")
    ok = ((k == "ttl" and re.fullmatch(r"\d{1,3}", v) and int(v) <= 255) or
          (k == "recv_buf_size" and re.fullmatch(r"\d{1,10}", v) and 1 <= int(v) < 2 ** 31) or
          (k == "transmit_only" and v in ("true", "false")))
    return None if ok else f"--lcm-url '{url}': option '{o[:40]}'; allowed: {_OPTS}"


def _host_port(url, rest, need_port):
    hp = rest.split("?", 1)[0]
    host, colon, port = hp.partition(":")
    if need_port and not colon:
        return None, f"--lcm-url '{url}': no port; allowed: tcpq://HOST:1..65535"
    return host, (_port(url, port) if colon else None)


def _udpm(url, rest):
    host, err = _host_port(url, rest, False)
    if err:
        return err
    host = host or "239.255.76.67"
    try:
        ok = ipaddress.IPv4Address(host).is_multicast
    except ValueError:
        ok = False
    if not ok:
        return (f"--lcm-url '{url}': address '{host}'; allowed: an IPv4 multicast group "
                f"224.0.0.0 .. 239.255.255.255")
    opts = rest.split("?", 1)[1] if "?" in rest else ""
    for o in filter(None, opts.split("&")):
        if (e := _option(url, o)):
            return e
    return None


def _tcpq(url, rest):
    host, err = _host_port(url, rest, True)
    if err:
        return err
    try:
        loop = host == "localhost" or ipaddress.IPv4Address(host).is_loopback
    except ValueError:
        loop = False
    return None if loop else (f"--lcm-url '{url}': host '{host}'; allowed: loopback only "
                              f"(127.x.x.x, localhost)")


def check(url: str | None) -> str | None:
    """None if usable, else the reason ("--lcm-url 'U': ...")."""
    if not url:
        return None
    prov, sep, rest = url.partition("://")
    if not sep:
        return f"--lcm-url '{url}': not PROVIDER://...; allowed: udpm, tcpq, memq, file"
    if prov == "udpm":
        return _udpm(url, rest)
    if prov == "tcpq":
        return _tcpq(url, rest)
    if prov == "memq":
        return None
    if prov == "file":
        return None if rest and not rest.startswith("?") else f"--lcm-url '{url}': no file name"
    return f"--lcm-url '{url}': provider '{prov[:20]}'; allowed: udpm, tcpq, memq, file"
