"""Drive satmd-ctrl (lockstep) with hostile sensor frames over LCM; print what it reported.

Run inside a private network namespace (python -m satmd_tools.bus.lcm_netns -- python THIS
SATMD_CTRL SCENARIO). Prints one JSON object: the last ctrl_status fields, the seqs the
commands answered, the controller's exit status and its last stderr line.

Scenarios:
  seq_poison  frames 0..9, one frame with seq 2^62, frames 10..19, then seq 2^62 and 0
              alternating ten times, then frames 1..10 of the new run
  garbage     five UDP datagrams on the group that are not LCM, then frames 0..9
  wild_t_s    frames 0..19 whose t_s is 1e300, NaN, -5 or seq x 1000 s (the rig's is seq / 500)
"""

import json
import math
import os
import socket
import signal
import subprocess
import sys
import time

import lcm

from satmd_tools import binaries
from satmd_tools.analysis import lcmlog

ERR = binaries.spool()

lcmlog.load_types()
from satmd.ctrl_status import ctrl_status  # noqa: E402
from satmd.damper_cmd import damper_cmd  # noqa: E402
from satmd.sensor_frame import sensor_frame  # noqa: E402

HUGE = 1 << 62


def frame(seq, t_s=None):
    f = sensor_frame()
    f.utime, f.seq = int(time.time() * 1e6), seq
    f.t_s = (seq % 100000) / 500.0 if t_s is None else t_s
    f.accel_primary_mps2, f.lvdt_rel_m = 0.2, 1e-4
    return f.encode()


def seq_poison():
    return ([*range(10), HUGE, *range(10, 20)] + [HUGE, 0] * 10 + list(range(1, 11)))


def garbage():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_TTL, 0)
    for i in range(5):
        s.sendto(b"not an LCM datagram %d" % i, ("239.255.76.67", 7667))
    s.close()
    return list(range(10))


WILD = [1e300, math.nan, -5.0, None]


def wild_t_s():
    return [(q, WILD[q % 4] if WILD[q % 4] is not None else q * 1000.0) for q in range(20)]


SCENARIOS = {"seq_poison": seq_poison, "garbage": garbage, "wild_t_s": wild_t_s}


def main():
    ctrl = subprocess.Popen([sys.argv[1], "--mode", "lockstep", "--status-hz", "500"],
                            stderr=ERR)  # a file, not a pipe read at the end
    lc = lcm.LCM(os.environ["LCM_DEFAULT_URL"])
    status, cmds = [], []
    lc.subscribe("SATMD_STATUS", lambda c, d: status.append(ctrl_status.decode(d)))
    lc.subscribe("SATMD_CMD", lambda c, d: cmds.append(damper_cmd.decode(d)))
    t0 = time.monotonic()
    while not status and time.monotonic() - t0 < 5:
        lc.handle_timeout(50)
    for item in SCENARIOS[sys.argv[2]]():
        seq, t_s = item if isinstance(item, tuple) else (item, None)
        lc.publish("SATMD_SENSOR", frame(seq, t_s))
        end = time.monotonic() + 0.01
        while time.monotonic() < end:
            lc.handle_timeout(5)
    end = time.monotonic() + 0.3
    while time.monotonic() < end:
        lc.handle_timeout(10)
    ctrl.send_signal(signal.SIGTERM)
    try:
        ctrl.wait(timeout=5)
        rc = ctrl.returncode
    except subprocess.TimeoutExpired:
        ctrl.kill()
        ctrl.wait()
        rc = "hung"
    s = status[-1]
    err = binaries.spooled(ERR)
    out = {k: getattr(s, k) for k in s.__slots__}
    out.update(cmd_seqs=[c.seq for c in cmds], cmd_flags=[c.flags for c in cmds], exit=rc,
               stderr=err,
               last_line=(err.strip().splitlines() or [""])[-1])
    print(json.dumps(out))


if __name__ == "__main__":
    main()
