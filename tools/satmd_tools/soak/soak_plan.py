"""The soak's fault plan, seeded and fixed before the run: every fault an event at one sensor
frame sequence number (direction "sensor": the rig's frame; "cmd": the command answering
it), at least SPACING frames apart, none in the warm-up or near the end; a controller
restart takes three slots (the loop is down for up to ~150 ms).

    plan = make_plan(seed=1, n_frames=1_800_000, hours=1.0)
    plan.sensor[seq] -> ("loss" | "burst" | "dup" | ..., parameter)
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

# faults per hour of run (rig time), per direction; each class at least once per run
SENSOR_PER_H = {"loss": 120, "burst": 30, "dup": 120, "reorder": 60, "nan": 120,
                "range": 120, "seq_jump": 60, "delay": 30, "garbage": 60}
CMD_PER_H = {"loss": 120, "burst": 30, "dup": 120, "reorder": 60, "nan": 60, "range": 60,
             "delay": 30}
SPACING = 200        # frames between two events (0.4 s at 500 Hz)
WARM_FRAMES = 1000   # no fault in the first 2 s
END_GUARD = 1000     # ... nor in the last 2 s
BURST_LEN = (2, 8)   # frames (or commands) dropped in a row


@dataclass
class Plan:
    seed: int
    n_frames: int
    sensor: dict = field(default_factory=dict)   # seq -> (class, parameter)
    cmd: dict = field(default_factory=dict)
    restarts: list = field(default_factory=list)  # seqs where the controller goes down

    def planned(self):
        """{"sensor": {class: n}, "cmd": {...}, "restart": n} as scheduled."""
        out = {"sensor": {}, "cmd": {}, "restart": len(self.restarts)}
        for d in ("sensor", "cmd"):
            for cls, _ in getattr(self, d).values():
                out[d][cls] = out[d].get(cls, 0) + 1
        return out


def _counts(per_h: dict, hours: float) -> dict:
    return {k: max(1, round(v * hours)) for k, v in per_h.items()}


def _param(rng: random.Random, direction: str, cls: str):
    if cls == "burst":
        return rng.randint(*BURST_LEN)
    if cls == "seq_jump":  # beyond the controller's window; 2^62 as row 1 of the issue
        return rng.choice([10 ** 9, 1 << 62])
    if cls == "range":     # sensor: far beyond any input limit; cmd: +1e6 or -5 V
        return rng.choice([1e6, -1e6] if direction == "sensor" else [1e6, -5.0])
    return None


def make_plan(seed: int, n_frames: int, hours: float, restarts: int) -> Plan:
    """Events for a run of n_frames frames lasting `hours` of rig time; ValueError when
    they do not fit (a run too short for one of each class)."""
    rng = random.Random(seed)
    jobs = [("sensor", c) for c, n in _counts(SENSOR_PER_H, hours).items() for _ in range(n)]
    jobs += [("cmd", c) for c, n in _counts(CMD_PER_H, hours).items() for _ in range(n)]
    n_slots = (n_frames - WARM_FRAMES - END_GUARD) // SPACING
    need = len(jobs) + 3 * restarts
    if n_slots < need:
        raise ValueError(f"soak plan: {need} slots of {SPACING} frames needed for "
                         f"{len(jobs)} faults and {restarts} restarts, the run has {n_slots} "
                         f"({n_frames} frames): run longer or with fewer restarts")
    plan = Plan(seed=seed, n_frames=n_frames)
    # restarts evenly spread, each followed by two empty slots
    taken = set()
    for i in range(restarts):
        s = (i + 1) * n_slots // (restarts + 1)
        s = min(max(s, 0), n_slots - 3)
        while s in taken or s + 1 in taken or s + 2 in taken:
            s -= 1
        taken.update((s, s + 1, s + 2))
        plan.restarts.append(WARM_FRAMES + s * SPACING)
    free = [s for s in range(n_slots) if s not in taken]
    rng.shuffle(jobs)
    for (direction, cls), s in zip(jobs, sorted(rng.sample(free, len(jobs)))):
        seq = WARM_FRAMES + s * SPACING + rng.randrange(SPACING // 2)
        getattr(plan, direction)[seq] = (cls, _param(rng, direction, cls))
    plan.restarts.sort()
    return plan
