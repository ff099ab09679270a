"""A study file (TOML): parse and validate it into a StudySpec.

[study] and [set] are read here; the kind's own table ([grid], [optimise], [montecarlo])
by its module, study/kind_<name>.py (listed by study/kinds.py). The format, with an example
of every table: tools/README.md, Studies.

Every error is one line, `FILE:LINE: [table] key = value: what is wrong; allowed: ...`
(SpecError). `load(path_or_dict)` is the entry point; a dict (the same content as the TOML)
works too, its errors name "<dict>" instead of a line.
"""

from __future__ import annotations

import difflib
import os
import re
import tomllib
from dataclasses import dataclass, field

from ..params import emu
from . import kinds
from .kind_montecarlo import MonteCarloSpec  # noqa: F401 (the API's names)
from .tomllines import TOKENS, KeyLines
from .vocab import INDEX_NAMES, METHODS, OptimiseSpec  # noqa: F401 (the API's names)
from .vocab import NOVALUE as _NOVALUE

TABLES = {"study": ("name", "model", "kind", "indices", "description", "batch", "cite",
                   "keep"),
          "set": None, **{k.TABLE: k.KEYS for k in kinds.KIND.values()}}
KEEP = ("frm",)   # [study] keep: "frm" stores each run's curve (OUT/frm/<key>.parquet)
MAX_FILE_BYTES = 16 << 20   # a study file is a few hundred bytes


class SpecError(ValueError):
    """A study file is not valid; str() is one line naming file:line, key, value and what
    is allowed."""

    def __init__(self, message, file=None, line=None, key=None, value=None, allowed=None):
        super().__init__(message)
        self.file, self.line, self.key, self.value, self.allowed = file, line, key, value, allowed


@dataclass
class StudySpec:
    name: str
    model: str
    kind: str
    indices: list
    set: dict = field(default_factory=dict)
    grid: dict = field(default_factory=dict)        # key -> list of values
    optimise: OptimiseSpec | None = None
    montecarlo: MonteCarloSpec | None = None
    batch: int | None = None
    description: str = ""
    cite: str = ""              # what the study reproduces (thesis table/figure/page)
    keep: list = field(default_factory=list)   # per-run extras stored: "frm" (the curve)
    source: str = "<dict>"
    text: str = ""

    @property
    def varied(self) -> list:
        return kinds.of(self).varied(self)

    @property
    def objective(self) -> dict:
        return kinds.objective(self)

    @property
    def objectives(self) -> list | None:
        """Several indices minimised together (nsga-ii / tpe: a Pareto front), else None."""
        return getattr(self.optimise, "objectives", None) if self.optimise else None


def fmt_value(v) -> str:
    """A value as TOML would write it."""
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_k(k)} = {fmt_value(x)}" for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt_value(x) for x in v) + "]"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return '"' + v.replace('"', '\\"') + '"'
    return f"{v:g}" if isinstance(v, float) else str(v)


def _k(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else f'"{k}"'


class _Ctx:
    """What the parsers of a study file share: where a key is (for the error line) and the
    checks of rig-emu keys and values; the kind modules (study/kind_*.py) get it too."""

    def __init__(self, source: str, text: str | None):
        self.source = source
        self.lines = KeyLines(text) if text else None

    def fail(self, path, value, problem, allowed=None):
        no = None   # a kind's table may be written in another spelling ([optimize])
        for t in kinds.SPELLINGS.get(path[0], path[:1]) if self.lines else ():
            no = no or self.lines.line(t, *path[1:])
        where = f"{self.source}:{no}" if no else self.source
        table, *rest = path
        key = ".".join(_k(p) for p in rest)
        shown = f"[{table}] {key}" if key else f"[{table}]"
        if value is not _NOVALUE:
            shown += f" = {fmt_value(value)}"
        msg = f"{where}: {shown}: {problem}"
        if allowed:
            msg += f"; allowed: {allowed}"
        raise SpecError(msg, self.source, no, ".".join([table, *rest]), value, allowed)

    @staticmethod
    def flatten(d: dict) -> dict:
        """{'tmd': {'beta': x}} (a bare dotted key in TOML) -> {'tmd.beta': x}, when 'tmd' is
        a rig-emu section; quoted keys ("tmd.beta") pass as they are."""
        sections = {k.split(".")[0] for k in emu.param_table()}
        out = {}
        for k, v in d.items():
            if "." not in k and k in sections and isinstance(v, dict):
                for k2, v2 in v.items():
                    out[f"{k}.{k2}"] = v2
            else:
                out[k] = v
        return out

    def check_key(self, table, key, value):
        """The canonical rig-emu key of `key` (an error with did-you-mean when unknown)."""
        table_path = table if isinstance(table, tuple) else (table,)
        if key not in emu.param_table():
            near = difflib.get_close_matches(key, list(emu.param_table()), n=3)
            hint = f" (did you mean {', '.join(near)}?)" if near else ""
            self.fail((*table_path, key), value, f"unknown rig-emu key '{key}'{hint}",
                      "a key of `./satmd params` (rig-emu params --json)")
        return emu.canonical(key)

    def check_value(self, path, key, v, shown=_NOVALUE):
        """v must be a value rig-emu takes for key; `shown` is what the file wrote (an axis)."""
        err = emu.check_value(key, v)
        if err:
            if shown is not _NOVALUE:
                err = f"its value {fmt_value(v)} is {err}"
            self.fail(path, v if shown is _NOVALUE else shown, err,
                      emu.describe_range(emu.param_table()[key]))

    def int(self, path, v, lo, what="an integer", note=""):
        if isinstance(v, bool) or not isinstance(v, int) or v < lo:
            self.fail(path, v, f"must be {what}", f"an integer >= {lo}{note}")
        return v

    def known(self, path, t, keys):
        """Every key of the table t (at path) is one of keys."""
        for key in t:
            if key not in keys:
                self.fail((*path, key), t[key], f"unknown key '{key}'", ", ".join(keys))

    def table(self, d, name, kind, example, keys):
        """The kind's table [name] (or one of its spellings), its keys among `keys`."""
        t = next((d[n] for n in kinds.SPELLINGS[name] if n in d), None)
        if not isinstance(t, dict):
            self.fail((name,), _NOVALUE, f'kind = "{kind}" needs a [{name}] table',
                      "see examples/" + example)
        self.known((name,), t, keys)
        return t


def _study(ctx, d) -> dict:
    s = d.get("study")
    if not isinstance(s, dict):
        ctx.fail(("study",), _NOVALUE, "missing table [study]",
                 "[study] with name, model and kind = " + " | ".join(f'"{k}"' for k in kinds.KINDS))
    ctx.known(("study",), s, TABLES["study"])
    model = s.get("model")
    if not isinstance(model, str):
        ctx.fail(("study", "model"), model if model is not None else _NOVALUE,
                 "missing or not a string", "a model of `./satmd models`")
    if model not in emu.model_names():
        ctx.fail(("study", "model"), model, f"unknown model '{model}'",
                 ", ".join(emu.model_names()))
    kind = s.get("kind")
    kind = kinds.ALIASES.get(kind, kind)
    if kind not in kinds.KINDS:
        ctx.fail(("study", "kind"), s.get("kind", _NOVALUE), "unknown or missing study kind",
                 ", ".join(f'"{k}"' for k in kinds.KINDS))
    indices = s.get("indices", ["I1", "I2"])
    if isinstance(indices, str):
        indices = [indices]
    bad = [ix for ix in indices if ix not in INDEX_NAMES] if isinstance(indices, list) else []
    if not isinstance(indices, list) or not indices or bad:
        ctx.fail(("study", "indices"), indices,
                 f"unknown index name '{bad[0]}'" if bad else "must be a list of index names",
                 ", ".join(INDEX_NAMES))
    name = s.get("name", os.path.splitext(os.path.basename(ctx.source))[0])
    if not isinstance(name, str) or not name.strip():
        ctx.fail(("study", "name"), name, "must be a non-empty string", 'e.g. "beta-w grid"')
    batch = s.get("batch")
    if batch is not None:
        ctx.int(("study", "batch"), batch, 1)
    cite = s.get("cite", "")
    if not isinstance(cite, str):
        ctx.fail(("study", "cite"), cite, "must be a string",
                 'e.g. "Liedes 2009, ch. 5, the figure of I1 against f_max"')
    keep = s.get("keep", [])
    if isinstance(keep, str):
        keep = [keep]
    if not isinstance(keep, list) or any(k not in KEEP for k in keep):
        ctx.fail(("study", "keep"), keep, "unknown item to keep",
                 ", ".join(f'"{k}"' for k in KEEP) + " (a list)")
    return dict(name=name, model=model, kind=kind, indices=list(indices), batch=batch,
                description=str(s.get("description", "")), cite=cite, keep=list(keep))


def _sets(ctx, d) -> dict:
    raw = d.get("set", {})
    if not isinstance(raw, dict):
        ctx.fail(("set",), raw, "must be a table", '[set] with "key" = value lines')
    out = {}
    for k, v in ctx.flatten(raw).items():
        key = ctx.check_key("set", k, v)
        ctx.check_value(("set", k), key, v)
        out[key] = float(v) if emu.is_number(v) else v
    return out


def parse_dict(d: dict, source: str = "<dict>", text: str | None = None) -> StudySpec:
    ctx = _Ctx(source, text)
    spellings = {t for names in kinds.SPELLINGS.values() for t in names}
    for k in d:
        if k not in TABLES and k not in spellings:
            ctx.fail((k,), _NOVALUE, f"unknown table [{k}]", ", ".join(f"[{t}]" for t in TABLES))
    spec = StudySpec(**_study(ctx, d), set=_sets(ctx, d), source=source, text=text or "")
    kind = kinds.of(spec)
    kind.parse(ctx, d, spec)
    for key in spec.varied if not kind.SET_MAY_OVERLAP else ():
        if key in spec.set:
            ctx.fail(("set", key), spec.set[key], f"'{key}' is also varied by the study",
                     "a key either in [set] or varied, not both")
    return spec


MAX_NESTING = 32   # arrays / inline tables inside each other; a study needs 2


def _check_nesting(text: str, source: str) -> None:
    """Refuse arrays and inline tables nested deeper than MAX_NESTING before parsing (the
    TOML parser recurses per level: 100 000 levels were a RecursionError traceback).
    Strings and comments are skipped; the count is of [ and { in values and headers. Dotted
    keys are limited to as many parts (the parser takes quadratic time in them: 100 000
    parts did not finish in a minute)."""
    depth, line, in_key, parts, inline = 0, 1, True, 1, []   # inline: the open [ and {
    for tok in TOKENS.findall(text):
        if tok == "\n":
            line += 1
            if depth == 0:
                in_key, parts = True, 1
        elif tok[0] in "\"'#":
            line += tok.count("\n")
        elif tok == "=":
            in_key = False
        elif tok == "." and in_key:
            parts += 1
            if parts > MAX_NESTING:
                raise SpecError(f"{source}:{line}: a dotted key of more than {MAX_NESTING} "
                                f"parts; allowed: at most {MAX_NESTING}", source, line)
        elif tok == "," and inline and inline[-1] == "{":
            in_key, parts = True, 1
        elif tok in "[{":
            depth += 1
            inline.append(tok)
            if tok == "{":
                in_key, parts = True, 1
            if depth > MAX_NESTING:
                raise SpecError(f"{source}:{line}: arrays or inline tables nested deeper "
                                f"than {MAX_NESTING} levels; allowed: at most {MAX_NESTING}",
                                source, line)
        elif tok in "]}":
            depth = max(0, depth - 1)
            if inline:
                inline.pop()


def decode_text(data: bytes, source: str) -> str:
    """A study file's bytes as text: UTF-8 (a BOM allowed), else one line naming the file,
    the line and the byte offset of the first byte that is not UTF-8."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise SpecError(f"{source}:{line}: byte offset {e.start} (0x{data[e.start]:02x}) is "
                        f"not UTF-8 ({e.reason}); allowed: a UTF-8 text file", source,
                        line) from None


def parse_text(text: str, source: str = "<string>") -> StudySpec:
    _check_nesting(text, source)
    try:
        d = tomllib.loads(text)
    except RecursionError:
        raise SpecError(f"{source}: nested too deeply to parse; allowed: at most "
                        f"{MAX_NESTING} levels", source) from None
    except tomllib.TOMLDecodeError as e:
        m = re.search(r"\(at line (\d+), column (\d+)\)", str(e))
        where = f"{source}:{m.group(1)}" if m else source
        raise SpecError(f"{where}: not valid TOML: {e}", source,
                        int(m.group(1)) if m else None) from None
    return parse_dict(d, source, text)


def load(path_or_dict) -> StudySpec:
    """A StudySpec from a study file's path, a dict of the same content, or a StudySpec."""
    if isinstance(path_or_dict, StudySpec):
        return path_or_dict
    if isinstance(path_or_dict, dict):
        return parse_dict(path_or_dict)
    path = os.fspath(path_or_dict)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_FILE_BYTES + 1)
    except OSError as e:
        raise SpecError(f"{path}: cannot read the study file: {e.strerror}", path) from None
    if len(data) > MAX_FILE_BYTES:
        raise SpecError(f"{path}: more than {MAX_FILE_BYTES} bytes; allowed: a study file "
                        f"of at most {MAX_FILE_BYTES} bytes", path)
    return parse_text(decode_text(data, path), path)
