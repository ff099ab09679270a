"""Drive satmd-ctrl (lockstep) with good and bad input over LCM; print what it reported.

Run inside a private network namespace (python -m satmd_tools.bus.lcm_netns -- python THIS
SATMD_CTRL). Prints one JSON object: the last ctrl_status fields, the commands answered,
the controller's exit status and its last stderr line.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time

import lcm

from satmd_tools import binaries
from satmd_tools.analysis import lcmlog

ERR = binaries.spool()

lcmlog.load_types()
from satmd.ctrl_params import ctrl_params  # noqa: E402
from satmd.ctrl_status import ctrl_status  # noqa: E402
from satmd.damper_cmd import damper_cmd  # noqa: E402
from satmd.sensor_frame import sensor_frame  # noqa: E402

# the mask bit of each online parameter is 1 << its online id (the parameter table);
# the ctrl_params field of a parameter is its key
TABLE = json.loads(subprocess.run([sys.argv[1], "--print-config", "--json"], capture_output=True,
                                  text=True, check=True).stdout)["params"]
MASK_BIT = {p["key"]: 1 << p["online_id"] for p in TABLE if p["online"]}

ctrl = subprocess.Popen([sys.argv[1], "--mode", "lockstep", "--status-hz", "500",
                         "--allow-writes", "1"],
                        stderr=ERR)  # a file, not a pipe read at the end
lc = lcm.LCM(os.environ["LCM_DEFAULT_URL"])
status, cmds = [], []
lc.subscribe("SATMD_STATUS", lambda c, d: status.append(ctrl_status.decode(d)))
lc.subscribe("SATMD_CMD", lambda c, d: cmds.append(damper_cmd.decode(d)))


def pump(s):
    end = time.monotonic() + s
    while time.monotonic() < end:
        lc.handle_timeout(10)


t0 = time.monotonic()
while not status and time.monotonic() - t0 < 5:
    lc.handle_timeout(50)


def frame(seq, **kw):
    f = sensor_frame()
    f.utime, f.seq, f.t_s = int(time.time() * 1e6), seq, seq / 500.0
    f.accel_primary_mps2, f.lvdt_rel_m = 0.2, 1e-4
    for k, v in kw.items():
        setattr(f, k, v)
    return f.encode()


def params(rid, **kw):
    p = ctrl_params()
    p.request_id, p.sender_id, p.mask = rid, 1, 0
    for key, v in kw.items():
        p.mask |= MASK_BIT[key]
        setattr(p, key, v)
    return p.encode()


lc.publish("SATMD_SENSOR", b"\x00\x01garbage-not-a-frame")        # undecodable
lc.publish("SATMD_SENSOR", frame(0))
pump(0.05)
lc.publish("SATMD_SENSOR", frame(1, accel_primary_mps2=math.nan))  # NaN: core rejects
pump(0.05)
lc.publish("SATMD_SENSOR", frame(2, accel_primary_mps2=1e4))       # beyond range
pump(0.05)
lc.publish("SATMD_SENSOR", frame(5))                                # 3, 4 lost
pump(0.05)
lc.publish("SATMD_SENSOR", frame(4))                                # out of order: ignored
pump(0.05)
lc.publish("SATMD_PARAMS", params(11, w_per_s=-5.0))                      # rejected: range
lc.publish("SATMD_PARAMS", params(12, law=7))                       # rejected: unknown law
lc.publish("SATMD_PARAMS", params(13, w_per_s=200.0, cmd_on_V=8.0))         # accepted
pump(0.05)
lc.publish("SATMD_SENSOR", frame(6))
pump(0.2)
s = status[-1]
# a stuck accelerometer: 120 more frames reading the same values (stuck_limit 100)
n_cmds = len(cmds)
for seq in range(7, 127):
    lc.publish("SATMD_SENSOR", frame(seq))
    end = time.monotonic() + 1.0
    while len(cmds) < n_cmds + seq - 6 and time.monotonic() < end:
        lc.handle_timeout(5)
pump(0.2)
stuck = status[-1]
ctrl.send_signal(signal.SIGTERM)
try:
    ctrl.wait(timeout=5)
    rc = ctrl.returncode
except subprocess.TimeoutExpired:
    ctrl.kill()
    ctrl.wait()
    rc = "hung"
err = binaries.spooled(ERR)
out = {k: getattr(s, k) for k in s.__slots__}
out.update(stuck={k: getattr(stuck, k) for k in ("frames_rejected_stuck", "steps_failsafe",
                                                  "frames_received", "last_seq")})
out.update(cmd_seqs=[c.seq for c in cmds][:n_cmds], cmd_V=[c.cmd_V for c in cmds], exit=rc,
           last_line=(err.strip().splitlines() or [""])[-1])
print(json.dumps(out))
