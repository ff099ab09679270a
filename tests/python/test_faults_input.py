"""Hostile or careless text given to the programs: refused with an error that names the
value, what was wrong and what is allowed (each test injects one fault)."""

import os
import subprocess

from satmd_tools.bus import lcm_run

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

LONG_W = "w_per_s=" + "0" * 160 + "115"   # 171 characters; the value is 115


def _ctrl(*args):
    return subprocess.run([lcm_run.satmd_ctrl_path(), *args], capture_output=True, text=True,
                          timeout=30)


def test_ctrl_set_over_159_characters_is_refused_not_truncated():
    # a --set KEY=VALUE longer than satmd-ctrl's 159-character buffer
    p = _ctrl("--set", LONG_W, "--print-config")
    assert p.returncode == 2, p.stdout[-300:]
    assert "171 characters, at most 159 allowed" in p.stderr, p.stderr
    assert "w_per_s=0" not in p.stdout


def test_ctrl_w_over_159_characters_is_refused():
    # the same through --w (the text form KEY=VALUE is built in the same buffer)
    p = _ctrl("--w", "0" * 160 + "115", "--print-config")
    assert p.returncode == 2 and "at most 159 allowed" in p.stderr, p.stderr


def test_ctrl_tiny_float_is_called_a_number():
    # 1e-50 underflows a float: the message must not call it "not a finite number"
    p = _ctrl("--set", "w_per_s=1e-50", "--print-config")
    assert p.returncode == 2
    assert "too small for a float" in p.stderr and "not a finite" not in p.stderr, p.stderr


BLOCKING_URL = "udpm://239.255.76.67:0?ttl=0"   # liblcm's self test waits for good on port 0


def _emu():
    from satmd_tools.run import runner
    return runner.rig_emu_path()


def _logger():
    return os.path.join(os.path.dirname(lcm_run.satmd_ctrl_path()), "satmd-logger")


def test_lcm_url_port_0_refused_up_front_by_every_program(tmp_path):
    # --lcm-url with port 0: before, satmd-ctrl blocked inside liblcm, --duration ignored
    runs = {"satmd-ctrl": [lcm_run.satmd_ctrl_path(), "--lcm-url", BLOCKING_URL,
                           "--duration", "0.2", "--rt", "off"],
            "rig-emu": [_emu(), "run", "--model", "fw-davbg", "--transport", "lcm",
                        "--lcm-url", BLOCKING_URL, "--out", str(tmp_path / "r")],
            "satmd-logger": [_logger(), "--lcm-url", BLOCKING_URL, str(tmp_path / "l.lcm")],
            "satmd set": [os.path.join(ROOT, "satmd"), "set", "--lcm-url", BLOCKING_URL,
                          "w_per_s=100"],
            "satmd analyze --follow": [os.path.join(ROOT, "satmd"), "analyze", "--follow",
                                       "--lcm-url", BLOCKING_URL]}
    for name, argv in runs.items():
        p = subprocess.run(argv, capture_output=True, text=True, timeout=10)
        assert p.returncode == 2, (name, p.returncode, p.stderr)
        assert "port '0'; allowed: a number in 1 .. 65535" in p.stderr, (name, p.stderr)


def test_lcm_url_refusals_name_the_part():
    # a unicast address, an unknown option, a remote tcpq host, an unknown provider
    for url, part in [("udpm://10.1.1.1:7667", "address '10.1.1.1'; allowed: an IPv4 "
                       "multicast group"),
                      ("udpm://239.255.76.67:7667?tll=0", "option 'tll=0'; allowed: ttl="),
                      ("tcpq://192.0.2.1:7700", "host '192.0.2.1'; allowed: loopback only"),
                      ("pigeon://x", "provider 'pigeon'; allowed: udpm, tcpq, memq, file")]:
        p = _ctrl("--lcm-url", url, "--duration", "0.2", "--rt", "off")
        assert p.returncode == 2 and part in p.stderr, (url, p.stderr)
        from satmd_tools.bus import lcm_url
        assert part in lcm_url.check(url), url
    from satmd_tools.bus import lcm_url, lcm_netns
    assert lcm_url.check(lcm_netns.URL) is None and lcm_url.check("memq://") is None


def test_duration_honoured_while_liblcm_blocks(tmp_path):
    # a tcpq server on loopback that accepts and never answers: liblcm blocks in its
    # handshake; --duration 0.5 still stops satmd-ctrl (exit 1, said why)
    import socket
    import time
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    port = srv.getsockname()[1]
    t0 = time.monotonic()
    p = _ctrl("--lcm-url", f"tcpq://127.0.0.1:{port}", "--duration", "0.5", "--rt", "off")
    took = time.monotonic() - t0
    srv.close()
    assert p.returncode == 1, p.stderr
    assert "still not set up after --duration 0.5 s" in p.stderr, p.stderr
    assert took < 3.0, took
