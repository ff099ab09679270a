"""The published numbers satmd is measured against (docs/physics.md, reference results and
laboratory rig): the one copy of the thesis table in code; tests, the CLI and the
emulator's index table read it from here.

THESIS: simulation results of the thesis (I1-optimal tuning, band 0.5 <= r <= 1.5).
RIG:    the laboratory rig (band 0.6 <= r <= 1.4; tuning 0.94 for DBG, 0.86 for DaVBG).
BARE_PRIMARY: the primary alone (I1 = 1/(2 zeta) = 50, I2 ~ 4.64).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Ref:
    I1: float
    I2: float
    label: str
    band: tuple = (0.5, 1.5)
    source: str = ""           # where in the thesis the value is published (CITATION.cff)


# Where the values come from. The project's spec (rig-model.md) records the thesis's
# chapters only. The thesis's table, figure and page of each value have not been located
# yet (docs/studies.md, Citing: how they were looked for and the page convention to use),
# and each string says so rather than guess; a paper quoting a value should take the exact
# table or figure from the thesis. When one is found, give that value its own string:
# "..., Table N, p. P" or "..., Fig. N, p. P" (printed page numbers).
THESIS_ID = "Liedes 2009 (Acta Univ. Oul. C 322, ISBN 978-951-42-9125-8)"
NOT_LOCATED = "table/figure and page not located yet (docs/studies.md, Citing)"
THESIS_CITE = (f"{THESIS_ID}, simulation results, ch. 3-5, I1-optimal tuning, "
               f"0.5 <= r <= 1.5 (rig-model.md sec. 5); {NOT_LOCATED}")
RIG_CITE = (f"{THESIS_ID}, laboratory rig, ch. 6-7, 0.6 <= r <= 1.4 "
            f"(rig-model.md sec. 6); {NOT_LOCATED}")
ANALYTIC_CITE = "analytic: I1 = 1/(2 zeta) of the primary alone (rig-model.md sec. 4)"


THESIS = {
    "ref-op": Ref(7.15, 3.20, "REF-OP optimal passive TMD", source=THESIS_CITE),
    "ref-isa": Ref(3.36, 1.92, "REF-ISA ideal semi-active", source=THESIS_CITE),
    "ref-dbg": Ref(6.23, 2.72, "REF-DBG practical, DBG", source=THESIS_CITE),
    "ref-vbg": Ref(8.24, 2.35, "REF-VBG practical, VBG", source=THESIS_CITE),
    "davbg": Ref(4.05, 2.32, "DaVBG practical, w = 115 1/s", source=THESIS_CITE),
}

RIG = {
    "rig-dbg": Ref(5.7, 2.00, "rig, DBG (beta 0.94)", (0.6, 1.4), RIG_CITE),
    "rig-davbg": Ref(4.1, 1.73, "rig, DaVBG (beta 0.86)", (0.6, 1.4), RIG_CITE),
}

BARE_PRIMARY = Ref(50.0, 4.64, "bare primary, zeta 1 % (analytic: I1 = 1/(2 zeta))",
                   source=ANALYTIC_CITE)
# rig-emu's model "bare" is the primary alone; shown beside its analytic values.
THESIS["bare"] = BARE_PRIMARY

# Models whose configuration is the thesis's own; `fw-davbg` (the firmware with a fixed w)
# is compared against REF-OP (the floor any semi-active controller must beat), the product
# `fw-auto` (accelerometers, realistic sensors, the scheduled phase) against REF-ISA (the
# ideal semi-active actuator) and its goals.
REFERENCE_MODELS = ("ref-op", "ref-isa", "ref-dbg", "ref-vbg", "davbg")
ALL_MODELS = REFERENCE_MODELS + ("fw-davbg", "fw-auto")
# the scenario suite's models side by side (satmd_tools.suite; here so that the CLI's parser
# names them without importing the study layer, which the VM's guest does not carry)
SUITE_MODELS = ("fw-auto", "fw-davbg", "ref-isa", "ref-op")
# the product's goals on the reference sweep (I1, I2 at most)
PRODUCT_GOAL = (3.40, 2.10)


def thesis(model: str):
    """The thesis values for a model name, or None if the thesis has none."""
    return THESIS.get(model)


def deviation_pct(value: float, ref: float) -> float:
    return 100.0 * (value - ref) / ref


def ordering(values: dict, index: str = "I1") -> list:
    """Model names sorted best (lowest) first by the given index."""
    return sorted(values, key=lambda m: values[m][index])


def thesis_ordering(index: str = "I1", models=REFERENCE_MODELS) -> list:
    return sorted((m for m in models if m in THESIS), key=lambda m: getattr(THESIS[m], index))


def ordering_holds(results: dict, index: str = "I1"):
    """Does the ordering of `results` ({model: {"I1":..,"I2":..}}) match the thesis's?

    Only models present in both are compared. Returns (holds, measured_order, thesis_order).
    """
    common = [m for m in REFERENCE_MODELS if m in results and m in THESIS]
    want = thesis_ordering(index, common)
    got = sorted(common, key=lambda m: results[m][index])
    return got == want, got, want
