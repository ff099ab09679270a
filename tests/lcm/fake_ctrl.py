"""A controller that misbehaves, for the rig's defences (run inside a private network
namespace): python fake_ctrl.py SCENARIO DURATION_S.

It says hello with a ctrl_status, then answers every sensor frame with a damper_cmd:
  bad_values  2 V, except NaN at seq % 50 == 10, 1e6 V at 20, -5 V at 30; before each answer
              a second LCM instance (another sender) answers the same seq with 9.9 V
  silent_at   answers with 2 V until the frame at t_s >= 1 s, then says nothing
"""

import os
import sys
import time

import lcm

from satmd_tools.analysis import lcmlog

lcmlog.load_types()
from satmd.ctrl_status import ctrl_status  # noqa: E402
from satmd.damper_cmd import damper_cmd  # noqa: E402
from satmd.sensor_frame import sensor_frame  # noqa: E402

URL = os.environ["LCM_DEFAULT_URL"]
SCENARIO, DURATION = sys.argv[1], float(sys.argv[2])
good = lcm.LCM(URL)
rogue = lcm.LCM(URL)


def cmd(seq, v):
    c = damper_cmd()
    c.utime, c.seq, c.cmd_V, c.mode = int(time.time() * 1e6), seq, v, 1
    return c.encode()


def value(seq):
    return {10: float("nan"), 20: 1e6, 30: -5.0}.get(seq % 50, 2.0)


def on_frame(_, data):
    f = sensor_frame.decode(data)
    if SCENARIO == "bad_values":
        rogue.publish("SATMD_CMD", cmd(f.seq, 9.9))
        good.publish("SATMD_CMD", cmd(f.seq, value(f.seq)))
    elif SCENARIO == "silent_at" and f.t_s < 1.0:
        good.publish("SATMD_CMD", cmd(f.seq, 2.0))


good.subscribe("SATMD_SENSOR", on_frame)
st = ctrl_status()
st.rt_note = st.last_reject = ""
st.mode = 1
end = time.monotonic() + DURATION
next_hello = 0.0
while time.monotonic() < end:
    if time.monotonic() >= next_hello:
        st.utime = int(time.time() * 1e6)
        good.publish("SATMD_STATUS", st.encode())
        next_hello = time.monotonic() + 0.1
    good.handle_timeout(20)
