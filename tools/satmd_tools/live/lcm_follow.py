"""`./satmd analyze --follow`: the live loop's response, span by span, from the bus.

From SATMD_TRUTH, SATMD_STATUS and SATMD_PARAM_CHANGE, one line per span of rig time: the
excitation frequency, the RMS and peak of the primary displacement, the RMS of its
acceleration, the share of samples commanded above 5 V, the law and w in force. A change
ends the span early (the next starts with it: "changed", old -> new, who asked); --json
prints each span as a JSON object. Joins the live loop's namespace by itself.
"""

from __future__ import annotations

import json
import math
import os
import select
import sys
import time

from satmd_tools._lazy import numpy as np

from ..bus import lcm_url
from ..analysis import lcmlog
from ..params import paramtable

CHANNEL_TRUTH = "SATMD_TRUTH"
CHANNEL_STATUS = "SATMD_STATUS"
CHANNEL_CHANGE = "SATMD_PARAM_CHANGE"


class FollowError(RuntimeError):
    pass


def span_figures(t, x, xd, cmd, f_exc) -> dict:
    """The figures of one span (numpy arrays of equal length, at least 3 samples)."""
    xc = x - x.mean()
    acc = np.gradient(xd, t)
    return {"t_from_s": float(t[0]), "t_to_s": float(t[-1]), "f_exc_hz": float(np.mean(f_exc)),
            "x_rms_um": float(1e6 * math.sqrt(np.mean(xc * xc))),
            "x_peak_um": float(1e6 * np.max(np.abs(x))),
            "a_rms_mps2": float(math.sqrt(np.mean((acc - acc.mean()) ** 2))),
            "on_pct": float(100.0 * np.mean(cmd > 5.0))}


class Spans:
    """Collects rig_truth batches into spans of span_s of rig time."""

    def __init__(self, span_s: float):
        self.span_s = span_s
        self.cols = {k: [] for k in ("t_s", "x_m", "xd_mps", "cmd_V", "f_exc_hz")}
        self.last_index = None
        self.gaps = 0

    def add(self, m) -> dict | None:
        if self.last_index is not None and m.first_index != self.last_index:
            self.gaps += 1
        self.last_index = m.first_index + m.n
        for k, v in self.cols.items():
            v.extend(getattr(m, k))
        t = self.cols["t_s"]
        if len(t) < 3 or t[-1] - t[0] < self.span_s:
            return None
        return self.cut()

    def cut(self) -> dict | None:
        """The figures of what has been collected (None under 3 samples); starts anew."""
        if len(self.cols["t_s"]) < 3:
            return None
        arr = {k: np.asarray(v, dtype=float) for k, v in self.cols.items()}
        for v in self.cols.values():
            v.clear()
        return span_figures(arr["t_s"], arr["x_m"], arr["xd_mps"], arr["cmd_V"],
                            arr["f_exc_hz"])


def _law_name(code) -> str:
    laws = paramtable.enum_values("law")
    return laws[code] if 0 <= code < len(laws) else str(code)


def _change(m) -> dict:
    from ..analysis.paramspans import SOURCES, _shown
    return {"key": m.key, "old": _shown(m.key, m.old_value), "new": _shown(m.key, m.new_value),
            "sender": int(m.sender_id), "request_id": int(m.request_id), "step": int(m.step),
            "source": SOURCES[m.source] if 0 <= m.source < len(SOURCES) else int(m.source)}


def follow(url=None, span_s=2.0, spans=None, idle_s=10.0, as_json=False, out=None) -> int:
    out = out or sys.stdout
    import lcm
    lcmlog.load_types()
    from satmd.ctrl_param_change import ctrl_param_change
    from satmd.ctrl_status import ctrl_status
    from satmd.rig_truth import rig_truth
    lc = lcm.LCM(url or os.environ.get("LCM_DEFAULT_URL", ""))
    acc = Spans(span_s)
    state = {"status": None, "done": [], "changed": [], "in_force": {}}

    def finish(fig):
        st = state["status"]
        if st is not None:
            fig.update(law=_law_name(st.law), w_per_s=float(st.w_per_s))
        fig.update(state["in_force"])  # what the changes say is newer than the status
        fig["gaps"] = acc.gaps
        if state["changed"]:
            fig["changed"], state["changed"] = state["changed"], []
        state["done"].append(fig)
        _print(fig, as_json, out)

    def on_truth(_ch, data):
        fig = acc.add(rig_truth.decode(data))
        if fig is not None:
            finish(fig)

    def on_change(_ch, data):
        c = _change(ctrl_param_change.decode(data))
        fig = acc.cut()  # the span so far ran with the old value
        if fig is not None and (spans is None or len(state["done"]) < spans):
            finish(fig)
        if c["key"] in ("law", "w_per_s"):
            state["in_force"][c["key"]] = c["new"]
        state["changed"].append(c)
        if not as_json:
            print(f"change at controller step {c['step']}: {c['key']} {c['old']} -> {c['new']} "
                  f"(sender {c['sender']}, request {c['request_id']})", file=out, flush=True)

    def on_status(_ch, data):
        state.update(status=ctrl_status.decode(data))
        state["in_force"].clear()  # the status now shows the changes

    lc.subscribe(CHANNEL_TRUTH, on_truth)
    lc.subscribe(CHANNEL_STATUS, on_status)
    lc.subscribe(CHANNEL_CHANGE, on_change)
    last = time.monotonic()
    while spans is None or len(state["done"]) < spans:
        r, _, _ = select.select([lc.fileno()], [], [], 0.5)
        if r:
            lc.handle()
            last = time.monotonic()
        elif time.monotonic() - last > idle_s:
            if not state["done"]:
                raise FollowError(f"no {CHANNEL_TRUTH} message within {idle_s:g} s (is a "
                                  f"real-time loop running? `./satmd live`)")
            print(f"satmd analyze --follow: the bus has been silent for {idle_s:g} s; "
                  f"stopped after {len(state['done'])} spans", file=sys.stderr)
            break
    return 0


def _print(fig: dict, as_json: bool, out) -> None:
    if as_json:
        print(json.dumps(fig), file=out, flush=True)
        return
    law = f"  {fig['law']} w {fig['w_per_s']:g} 1/s" if "law" in fig else ""
    if fig.get("changed"):
        law += "  (after " + ", ".join(f"{c['key']} {c['old']} -> {c['new']}"
                                       for c in fig["changed"]) + ")"
    print(f"t {fig['t_from_s']:7.1f}..{fig['t_to_s']:7.1f} s  f {fig['f_exc_hz']:6.2f} Hz  "
          f"x rms {fig['x_rms_um']:7.2f} um  peak {fig['x_peak_um']:7.2f} um  "
          f"a rms {fig['a_rms_mps2']:6.3f} m/s^2  on {fig['on_pct']:5.1f} %{law}",
          file=out, flush=True)


def cmd_follow(args) -> int:
    from .. import live
    url = getattr(args, "lcm_url", None) or os.environ.get("LCM_DEFAULT_URL", "")
    if (why := lcm_url.check(url)):  # liblcm would block on some URLs
        print(f"satmd: error: analyze --follow {why}", file=sys.stderr)
        return 2
    try:
        live.join("analyze --follow", explicit_url=bool(getattr(args, "lcm_url", None)))
        return follow(getattr(args, "lcm_url", None), args.span, args.spans, args.idle,
                      args.json)
    except (live.LiveError, FollowError) as e:
        print(f"satmd: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
