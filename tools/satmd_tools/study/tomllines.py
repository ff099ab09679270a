"""Where a key of a TOML file is: its line number, for error messages.

tomllib parses without positions, so this scans the text itself: table headers
([a.b], [[a.b]]), `key = value` lines (bare, quoted and dotted keys) and the keys of inline
tables on those lines ({ tol = 0.2, dist = "uniform" }), including values that continue
over several lines (arrays). It records the first line of every key path; a path is looked
up by its dotted form, so `"tmd.beta"` quoted and `tmd.beta` dotted are the same key here
(they name the same rig-emu key once the study is flattened).
"""

from __future__ import annotations

import re

_KEY = r'(?:"(?:[^"\\]|\\.)*"|\'[^\']*\'|[A-Za-z0-9_+-]+)'
_DOTTED = rf'{_KEY}(?:\s*\.\s*{_KEY})*'
_HEADER = re.compile(rf'^\s*\[\[?\s*({_DOTTED})\s*\]\]?')
_KEYVAL = re.compile(rf'^\s*({_DOTTED})\s*=')
_INNER = re.compile(rf'[{{,]\s*({_DOTTED})\s*=')
_PART = re.compile(_KEY)
# TOML text as tokens: strings (triple-quoted ones first; an unterminated one ends at the
# line's end, a triple-quoted one at the file's), comments, and the characters that count
TOKENS = re.compile(r'"""(?:\\.|[^\\])*?(?:"""|\\?\Z)|\'\'\'.*?(?:\'\'\'|\Z)|"(?:\\.|[^"\\\n])*"?'
                    r"|'[^'\n]*'?|#[^\n]*|[\n=.,\[\]{}]", re.S)


def split_key(dotted: str) -> list:
    """'a."b.c".d' -> ['a', 'b.c', 'd']."""
    return [s[1:-1] if s[0] in "\"'" else s for s in _PART.findall(dotted)]


def _code_and_depth(line: str, depth: int):
    """The line without its comment, and the bracket depth after it (strings skipped)."""
    for m in TOKENS.finditer(line):
        if m.group()[0] == "#":
            return line[:m.start()], depth
        if m.group() in ("[", "{", "]", "}"):
            depth += 1 if m.group() in "[{" else -1
    return line, depth


class KeyLines:
    """Line numbers (1-based) of the keys of one TOML text."""

    def __init__(self, text: str):
        self.lines: dict = {}
        header: list = []
        pending: list = []   # the key whose value continues on the next lines
        depth = 0
        for no, raw in enumerate(text.splitlines(), start=1):
            code, new_depth = _code_and_depth(raw, depth)
            if depth <= 0:
                m = _HEADER.match(code)
                if m and not _KEYVAL.match(code):
                    header = split_key(m.group(1))
                    self._put(header, no)
                    depth = 0
                    continue
                m = _KEYVAL.match(code)
                if m:
                    pending = header + split_key(m.group(1))
                    self._put(pending, no)
                    self._inner(pending, code[m.end():], no)
            else:
                self._inner(pending, code, no)
            depth = max(new_depth, 0)

    def _put(self, path, no):
        self.lines.setdefault(".".join(path), no)

    def _inner(self, path, rest, no):
        for m in _INNER.finditer(rest):
            self._put(path + split_key(m.group(1)), no)

    def line(self, *path) -> int | None:
        """The line of the key path, else of its nearest parent that has one."""
        parts = [str(p) for p in path]
        while parts:
            no = self.lines.get(".".join(parts))
            if no is not None:
                return no
            parts.pop()
        return None
