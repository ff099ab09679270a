"""The study kinds, one module each: study/kind_<name>.py. A new kind is one new module
here, found by its file name; nothing else names it. A kind module defines

    NAME, ORDER (its place in lists and messages), ALIASES ({spelling: NAME})
    TABLE, TABLE_ALIASES, KEYS     the TOML table it reads and its keys (None: any rig-emu key)
    SET_MAY_OVERLAP                whether a [set] key may also be one it varies
    parse(ctx, d, spec)            reads its table into spec (errors through ctx.fail)
    varied(spec), total(spec)      the keys it varies, the number of runs it makes
    objective(spec)                optional: index -> weight (default: the first index)
    run(spec, study, out_dir, workers) -> attrs of the result frame (study: runner._Study)
    summary(s)                     `./satmd study`'s table after the best point (cli_study)
    report(r, df, keys, indices, out_dir, spec) -> paths (r: satmd_tools.study.report)
"""

from __future__ import annotations

import importlib
import os
import pkgutil


def _load() -> dict:
    found = [importlib.import_module(f"{__package__}.{m.name}")
             for m in pkgutil.iter_modules([os.path.dirname(__file__)])
             if m.name.startswith("kind_")]
    return {k.NAME: k for k in sorted(found, key=lambda k: k.ORDER)}


KIND = _load()                 # name -> module, in ORDER
KINDS = tuple(KIND)
ALIASES = {a: k.NAME for k in KIND.values() for a in k.ALIASES}
SPELLINGS = {k.TABLE: (k.TABLE, *k.TABLE_ALIASES) for k in KIND.values()}   # table -> names


def of(spec):
    """The kind module of a StudySpec."""
    return KIND[spec.kind]


def objective(spec) -> dict:
    f = getattr(of(spec), "objective", None)
    return f(spec) if f else {spec.indices[0]: 1.0}
