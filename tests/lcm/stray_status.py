"""A stray ctrl_status sender (run inside a private network namespace):
python stray_status.py COUNT INTERVAL_S [SESSION_ID]: publishes COUNT ctrl_status messages
of its own session from its own LCM instance (another address and port than any
controller), INTERVAL_S apart, and never answers a frame."""

import os
import sys
import time

import lcm

from satmd_tools.analysis import lcmlog

lcmlog.load_types()
from satmd.ctrl_status import ctrl_status  # noqa: E402

count, interval = int(sys.argv[1]), float(sys.argv[2])
lc = lcm.LCM(os.environ["LCM_DEFAULT_URL"])
st = ctrl_status()
st.rt_note = st.last_reject = "stray"
st.mode = 1
st.session_id = int(sys.argv[3]) if len(sys.argv) > 3 else 0x5747A7
for _ in range(count):
    st.utime = int(time.time() * 1e6)
    lc.publish("SATMD_STATUS", st.encode())
    time.sleep(interval)
