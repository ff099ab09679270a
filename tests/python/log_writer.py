"""Logs written for the tests: a RunData as an lcm-logger log, as rig-emu and satmd-ctrl
would have put it on the bus (satmd_tools.analysis.lcmlog reads them back)."""

import json
import zlib

from satmd_tools.analysis import lcmlog
from satmd_tools.analysis.rundata import RunData


def write_run(path: str, run: RunData, batch: int = 4, channel_prefix="SATMD_",
              drop_batches=(), repeat_batches=(), status=None, changes=None) -> None:
    """Write a RunData as an lcm-logger-format log (run_info + rig_truth batches).

    drop_batches / repeat_batches
    (batch numbers) simulate loss and duplication on the wire. status: {batch number:
    (law, w_per_s)} writes a ctrl_status naming that batch's frame after it. changes:
    {batch number: [(key, old, new), ...]} writes a ctrl_param_change each after it.
    """
    import lcm

    types = {c.__name__: c for c in lcmlog.load_types().values() if not lcmlog.is_legacy(c)}
    ev = lcm.EventLog(path, "w", overwrite=True)
    info = types["run_info"]()
    info.model = run.model
    info.transport = run.meta.get("transport", "inproc")
    info.k_Npm = run.k_Npm
    info.analysis_rate_hz = run.rate_hz
    info.sim_rate_hz = float(run.meta.get("sim_rate_hz", 0.0))
    info.ctrl_rate_hz = run.rate_hz / batch
    info.params_json = json.dumps(run.meta.get("params", {}))
    info.counters_json = json.dumps(run.meta.get("counters", {}))
    ut = 1_700_000_000_000_000
    ev.write_event(ut, channel_prefix + "RUN", seal(info))
    n = run.n
    for b, i0 in enumerate(range(0, n, batch)):
        m = types["rig_truth"]()
        m.utime = ut + b
        m.seq = b
        m.first_index = i0
        m.analysis_rate_hz = run.rate_hz
        i1 = min(n, i0 + batch)
        m.n = i1 - i0
        for c in lcmlog.TRUTH_COLUMNS:
            col = run.columns.get(c)
            m.__setattr__(c, list(col[i0:i1]) if col is not None else [0.0] * m.n)
        if b in drop_batches:
            continue
        data = seal(m)
        ev.write_event(m.utime, channel_prefix + "TRUTH", data)
        if b in repeat_batches:
            ev.write_event(m.utime, channel_prefix + "TRUTH", data)
        if status and b in status:
            st = types["ctrl_status"]()
            st.utime, st.last_seq, st.step = m.utime, b, b
            st.law, st.w_per_s = status[b]
            st.rt_note = st.last_reject = ""
            ev.write_event(m.utime, channel_prefix + "STATUS", st.encode())
        for key, old, new in (changes or {}).get(b, ()):
            c = types["ctrl_param_change"]()
            c.utime, c.step, c.request_id, c.sender_id = m.utime, b, 1000 + b, 1
            c.key, c.unit, c.old_value, c.new_value = key, "", float(old), float(new)
            c.changes = c.request_id
            ev.write_event(m.utime, channel_prefix + "PARAM_CHANGE", c.encode())
    info.is_final = True
    info.sim_s = float(run["t_s"][-1])
    info.wall_s = float(run.meta.get("wall_s", 0.0))
    ev.write_event(ut + n, channel_prefix + "RUN", seal(info))
    ev.close()


def seal(msg) -> bytes:
    """msg's encoding with its crc32 (the last field) set as rig-emu sets it."""
    msg.crc32 = 0
    data = msg.encode()
    crc = zlib.crc32(data[:-4])
    msg.crc32 = crc - (1 << 32) if crc >= 1 << 31 else crc
    return data[:-4] + crc.to_bytes(4, "big")
