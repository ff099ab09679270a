"""Every reproduced value and every thesis study file names where in the thesis it comes
from (issue 21, docs/studies.md "Citing"): the thesis by its series number and ISBN, and
either the table or figure with its page ("Table N, p. P" / "Fig. N, p. P") or the plain
statement that these are not located yet. A citation dropped or left vague fails here."""

import pathlib
import re
import tomllib

import pytest

from satmd_tools.analysis import reference

ROOT = pathlib.Path(__file__).resolve().parents[2]
STUDIES = sorted((ROOT / "examples" / "thesis").glob("*.toml"))
# "Table 5, p. 63", "Fig. 4.12, p. 71", "Figs. 30-31, pp. 80-81"
LOCATED = re.compile(r"\b(Table|Tables|Fig\.|Figs\.) [0-9][0-9.\-]*, pp?\. [0-9]+")


def _check(where, text):
    assert "Liedes 2009" in text and "C 322" in text and "978-951-42-9125-8" in text, (
        f"{where}: {text!r} does not name the thesis (Liedes 2009, Acta Univ. Oul. C 322, "
        "ISBN 978-951-42-9125-8)")
    assert LOCATED.search(text) or reference.NOT_LOCATED in text, (
        f"{where}: {text!r} gives neither 'Table N, p. P' / 'Fig. N, p. P' nor "
        f"{reference.NOT_LOCATED!r}")


@pytest.mark.parametrize("model", sorted(set(reference.THESIS) - {"bare"}) + sorted(reference.RIG))
def test_each_reference_value_names_its_place_in_the_thesis(model):
    ref = reference.THESIS.get(model) or reference.RIG[model]
    _check(f"reference {model} (I1 {ref.I1}, I2 {ref.I2})", ref.source)


def test_bare_primary_is_cited_as_analytic():
    assert reference.BARE_PRIMARY.source.startswith("analytic")


def test_seven_thesis_studies():
    assert len(STUDIES) == 7, [p.name for p in STUDIES]


@pytest.mark.parametrize("path", STUDIES, ids=lambda p: p.stem)
def test_each_thesis_study_names_its_place_in_the_thesis(path):
    cite = tomllib.loads(path.read_text())["study"].get("cite", "")
    _check(path.relative_to(ROOT), cite)
