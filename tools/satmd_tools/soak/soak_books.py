"""The soak's judgement: RSS flat, books balanced, every injected fault seen in telemetry.

judge(phase docs) -> report {"ok", "failed", "phases": [{..., "checks": [...], "rss": ...}]};
table(report) -> the text printed by `make soak`. Each check names what it compares, the
expected value (from the relay's own counts), the value seen (ctrl_status of every
satmd-ctrl process, summed, or rig-emu's run counters) and the relation that must hold.
"""

from __future__ import annotations

RSS_BOUND_KB = 1024      # growth allowed after warm-up: 1 MiB + 1 % of the warm value
RSS_BOUND_FRAC = 0.01
RSS_WARM_S = 10.0        # per process: samples from this long after its first one


def decode_status(payload):
    if payload is None:
        return {}
    from satmd.ctrl_status import ctrl_status
    s = ctrl_status.decode(payload)
    return {k: getattr(s, k) for k in s.__slots__ if isinstance(getattr(s, k), (int, float))}


def _check(checks, group, name, expected, seen, rel="=="):
    lo, hi = expected if isinstance(expected, tuple) else (expected, expected)
    ok = {"==": lo <= seen <= hi, ">=": seen >= lo, "<=": seen <= hi}[rel]
    checks.append({"group": group, "name": name, "expected": expected, "seen": seen,
                   "relation": rel if lo == hi or rel != "==" else "in", "ok": bool(ok)})


class _View:
    """Sums over the controllers, the relay's counts and the rig's counters of one phase."""

    def __init__(self, doc):
        self.doc = doc
        self.ctrls = doc["controllers"]
        self.inj = doc["injected"]
        self.books = doc["relay_books"]
        c = doc["rig"].get("counters", {})
        self.rig = c
        self.link = c.get("controller", {})

    def S(self, key):
        return sum(int(c["status"].get(key, 0)) for c in self.ctrls)

    def I(self, d, *classes):
        return sum(int(self.inj.get(d, {}).get(k, 0)) for k in classes)

    def B(self, key):
        return int(self.books.get(key, 0))

    def L(self, key):
        return int(self.link.get(key, 0))


def _books_common(v, ck):
    _check(ck, "books", "rig frames sent = relay frames in", v.B("sensor_in"),
           v.L("frames_published"))
    fwd_real = v.B("sensor_out") - v.I("sensor", "dup", "seq_jump")
    _check(ck, "books", "relay frames in = forwarded + dropped (loss, burst, controller down)",
           v.B("sensor_in"), fwd_real + v.B("sensor_dropped_loss") + v.B("sensor_dropped_burst")
           + v.B("sensor_dropped_ctrl_down"))
    _check(ck, "books", "frames delivered = frames_received (every satmd-ctrl)",
           sum(c["books"].get("sensor_out", 0) for c in v.ctrls), v.S("frames_received"))
    bad = [c["pid"] for c in v.ctrls if c["books"].get("sensor_out", 0) !=
           c["status"].get("frames_received", -1)]
    _check(ck, "books", "satmd-ctrl processes whose own books differ", 0, len(bad))
    _check(ck, "books", "steps = commands the relay took (every satmd-ctrl)",
           sum(c["books"].get("cmd_in", 0) for c in v.ctrls), v.S("step"))
    _check(ck, "books", "relay commands in = forwarded - dup + dropped (loss, burst)",
           v.B("cmd_in"), v.B("cmd_out") - v.I("cmd", "dup") + v.B("cmd_dropped_loss")
           + v.B("cmd_dropped_burst"))
    _check(ck, "books", "garbage datagrams = datagrams_not_lcm", v.I("sensor", "garbage"),
           v.S("datagrams_not_lcm"))
    used = v.S("step") - v.S("steps_missing")
    # a frame may wait for the next tick when the controller is stopped (real time)
    slack = len(v.ctrls) if v.doc["mode"] == "real time" else 0
    _check(ck, "books", "frames_received = used (steps - steps_missing) + frames_out_of_order "
           "+ frames_skipped", (used + v.S("frames_out_of_order") + v.S("frames_skipped"),
                                used + v.S("frames_out_of_order") + v.S("frames_skipped") + slack),
           v.S("frames_received"))


def _faults_common(v, ck):
    _check(ck, "fault", "sensor loss + burst frames + reorder -> frames_lost",
           v.I("sensor", "loss", "burst_dropped", "reorder"), v.S("frames_lost"))
    _check(ck, "fault", "sensor dup + reorder + seq_jump -> frames_out_of_order",
           v.I("sensor", "dup", "reorder", "seq_jump"), v.S("frames_out_of_order"))
    _check(ck, "fault", "sensor seq_jump -> frames_seq_refused", v.I("sensor", "seq_jump"),
           v.S("frames_seq_refused"))
    _check(ck, "fault", "sensor garbage -> datagrams_not_lcm", v.I("sensor", "garbage"),
           v.S("datagrams_not_lcm"))
    _check(ck, "fault", "controller restarts -> ctrl_status.step resets", v.doc["restarts_done"],
           v.B("status_step_resets"))
    _check(ck, "fault", "controller restarts done = planned", v.doc["planned"]["restart"],
           v.doc["restarts_done"])
    # issue 17: every restart came from a new address (a new process) and was followed
    _check(ck, "fault", "controller restarts (each from a new address) -> rig "
           "controller_handovers", v.doc["restarts_done"], v.L("controller_handovers"))
    _check(ck, "fault", "satmd-ctrl processes = rig controller_sessions",
           len(v.ctrls), v.L("controller_sessions"))
    _check(ck, "fault", "satmd-ctrl processes = sender sockets", len(v.ctrls),
           v.doc.get("controller_senders", 0))
    _check(ck, "fault", "stray statuses sent (one per restart at least)",
           v.doc["restarts_done"], v.doc.get("stray_status_out", 0), ">=")
    _check(ck, "fault", "stray statuses -> rig status_wrong_sender (never followed)",
           v.doc.get("stray_status_out", 0), v.L("status_wrong_sender"), ">=")


def _lockstep(v, ck):
    frames, to, stale = v.L("frames_published"), v.L("timeouts"), v.L("stale_answers")
    wrong = v.L("commands_wrong_sender")  # a new controller's before its first status
    _check(ck, "books", "commands at the rig = answered frames (sent - timeouts) + stale answers"
           " + from a sender not followed", v.B("cmd_out"), frames - to + stale + wrong)
    _check(ck, "books", "rig commands_invalid = timeouts + not finite + out of range",
           to + v.rig.get("commands_not_finite", 0) + v.rig.get("commands_out_of_range", 0),
           v.rig.get("commands_invalid", 0))
    _check(ck, "fault", "sensor nan -> frames_rejected_nan", v.I("sensor", "nan"),
           v.S("frames_rejected_nan"))
    _check(ck, "fault", "sensor range -> frames_rejected_range", v.I("sensor", "range"),
           v.S("frames_rejected_range"))
    _check(ck, "fault", "cmd nan -> rig commands_not_finite", v.I("cmd", "nan"),
           v.rig.get("commands_not_finite", 0))
    _check(ck, "fault", "cmd range -> rig commands_out_of_range", v.I("cmd", "range"),
           v.rig.get("commands_out_of_range", 0))
    late = v.B("answers_late_unplanned")  # no fault: the machine's load
    border = v.B("answers_late_borderline")  # within 2 ms of the timeout
    ck.append({"group": "load", "name": "answers to untouched frames later than --lcm-timeout "
               "(+ within 2 ms of it) at the relay: load, no fault", "expected": "-",
               "seen": f"{late} (+{border})", "ok": True, "relation": "info"})
    # the rig's own wake-up decides whether a late answer is a timeout: at most late + border
    slack = late + border
    m = v.I("sensor", "delay") + v.I("cmd", "delay", "dup", "reorder")
    _check(ck, "fault", "sensor delay + cmd delay, dup, reorder (+ late answers) -> rig "
           "stale_answers", (m, m + slack) if slack else m, stale)
    n = (v.I("sensor", "loss", "burst_dropped", "reorder", "delay")
         + v.I("cmd", "loss", "burst_dropped", "reorder", "delay")
         + v.B("sensor_dropped_ctrl_down"))
    _check(ck, "fault", "frames unanswered (sensor loss, burst, reorder, delay; cmd loss, "
           "burst, reorder, delay; controller down; + late answers) -> rig timeouts",
           (n, n + slack) if slack else n, to)
    _check(ck, "books", "rig timeouts beyond the faults = stale answers beyond them (each late "
           "answer after its timeout)", to - n, stale - m)


def _realtime(v, ck):
    rx = v.L("commands_received")
    rx_all = rx + v.L("commands_after_run")  # the last 50 ms: received, not judged
    # commands of a new controller before its first status reached the rig: refused as from
    # a sender not followed (it is a candidate only once it announced its session)
    rx_all += v.L("commands_wrong_sender")
    _check(ck, "books", "rig commands_received = applied + unmatched + invalid + out of range "
           "+ stale", rx, v.L("commands_applied") + v.L("commands_unmatched")
           + v.L("commands_invalid") + v.L("commands_out_of_range") + v.L("commands_stale"))
    at_end = v.B("cmd_out_at_rig_end")
    _check(ck, "books", "commands forwarded until the rig's last run_info - received by the "
           "rig (in flight)", (0, 1), at_end - rx_all)
    skipped = v.S("frames_skipped")
    for cls, key in (("nan", "frames_rejected_nan"), ("range", "frames_rejected_range")):
        n = v.I("sensor", cls)
        _check(ck, "fault", f"sensor {cls} -> {key} (unless superseded: frames_skipped)",
               (max(0, n - skipped), n), v.S(key))
    _check(ck, "fault", "sensor delay (10 ms) -> steps_missing", v.I("sensor", "delay"),
           v.S("steps_missing"), ">=")
    _check(ck, "fault", "cmd nan -> rig commands_invalid", v.I("cmd", "nan"),
           v.L("commands_invalid"))
    _check(ck, "fault", "cmd range -> rig commands_out_of_range", v.I("cmd", "range"),
           v.L("commands_out_of_range"))
    _check(ck, "fault", "cmd dup + reorder -> rig commands_stale", v.I("cmd", "dup", "reorder"),
           v.L("commands_stale"))
    lost = v.S("step") + v.I("cmd", "dup") - rx_all - (v.B("cmd_out") - at_end)
    n = v.I("cmd", "loss", "burst_dropped")
    _check(ck, "fault", "cmd loss + burst -> commands sent (steps) - received at the rig",
           (n, n + 1), lost)
    gaps = v.B("cmd_gaps_unplanned")
    ck.append({"group": "load", "name": "commands > 50 ms apart at the relay, not a restart "
               "(load, no fault; losses beyond the restarts)", "expected": "-", "seen": gaps,
               "ok": True, "relation": "info"})
    _check(ck, "fault", "controller restarts -> rig controller_losses", v.doc["restarts_done"],
           v.L("controller_losses"), ">=")
    _check(ck, "fault", "rig controller_recoveries = controller_losses",
           v.L("controller_losses"), v.L("controller_recoveries"))


def _rss(doc, ck):
    by = {}
    for t, name, pid, kb in doc["rss"]:
        if kb is not None:
            by.setdefault(name, []).append((t, pid, kb))
    out = {}
    for name, s in by.items():
        first = {}
        for t, pid, kb in s:
            first.setdefault(pid, t)
        warm = [(t, pid, kb) for t, pid, kb in s if t - first[pid] >= RSS_WARM_S]
        w0 = warm[0][2] if warm else s[0][2]
        growth = max((kb for _, _, kb in warm), default=w0) - w0
        bound = int(RSS_BOUND_KB + RSS_BOUND_FRAC * w0)
        out[name] = {"start_kb": s[0][2], "end_kb": s[-1][2], "max_kb": max(kb for *_, kb in s),
                     "warm_kb": w0, "growth_kb": growth, "bound_kb": bound,
                     "samples": len(s), "processes": len(first)}
        if name != "relay":
            _check(ck, "rss", f"{name} RSS growth after {RSS_WARM_S:g} s warm-up [kB]",
                   bound, growth, "<=")
    return out


def judge(docs):
    phases = []
    for doc in docs:
        ck = []
        if "error" in doc["rig"]:
            _check(ck, "run", doc["rig"]["error"], 0, 1)
        else:
            _check(ck, "run", "rig-emu exit status", 0, doc["rig_exit"])
            v = _View(doc)
            _books_common(v, ck)
            _faults_common(v, ck)
            (_realtime if doc["mode"] == "real time" else _lockstep)(v, ck)
        rss = _rss(doc, ck)
        slim = {k: doc[k] for k in doc if k != "rss"}
        phases.append({**slim, "rss_summary": rss, "checks": ck,
                       "rss_samples": doc["rss"]})
    failed = sum(1 for p in phases for c in p["checks"] if not c["ok"])
    return {"ok": failed == 0, "failed": failed, "phases": phases}


def _fmt(x):
    if isinstance(x, tuple) or isinstance(x, list):
        return f"{x[0]}..{x[1]}"
    return str(x)


def table(report):
    out = []
    for p in report["phases"]:
        c = p["rig"].get("counters", {})
        out.append(f"\nphase {p['phase']} ({p['mode']}): {p['sim_s']:g} s rig time in "
                   f"{p['wall_s']:.0f} s wall; {c.get('frames', '?')} frames; "
                   f"{len(p['controllers'])} satmd-ctrl processes")
        out.append(f"  {'RSS [kB]':<12}{'start':>9}{'end':>9}{'max':>9}{'growth':>8}{'bound':>8}")
        for name, r in p["rss_summary"].items():
            out.append(f"  {name:<12}{r['start_kb']:>9}{r['end_kb']:>9}{r['max_kb']:>9}"
                       f"{r['growth_kb']:>8}{r['bound_kb']:>8}")
        inj = p["injected"]
        out.append("  injected: " + "; ".join(
            f"{d} " + ", ".join(f"{k} {n}" for k, n in sorted(inj.get(d, {}).items()))
            for d in ("sensor", "cmd")) + f"; restarts {p['restarts_done']}")
        out.append(f"  {'check':<84}{'expected':>12}{'seen':>10}  ok")
        for k in p["checks"]:
            out.append(f"  {k['name'][:84]:<84}{_fmt(k['expected']):>12}{k['seen']!s:>10}  "
                       f"{'ok' if k['ok'] else 'FAIL'}")
    return "\n".join(out)
