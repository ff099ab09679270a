"""This tool's sender id on the bus (`./satmd set`, `./satmd config`, `./satmd live`).

satmd-ctrl takes parameter writes only from the one sender id of its --allow-writes; every
request carries the sender's id, every answer echoes it. The id is --sender, else
$SATMD_SENDER, else 1.
"""

from __future__ import annotations

import os

SENDER_ENV = "SATMD_SENDER"
SENDER_MAX = 15


class SenderError(ValueError):
    """A sender id outside 1 .. SENDER_MAX: the message names the value and the range."""


def sender_id(text=None) -> int:
    """The sender id: text (--sender), else $SATMD_SENDER, else 1."""
    src = "--sender" if text is not None else SENDER_ENV
    if text is None:
        text = os.environ.get(SENDER_ENV, "1")
    try:
        v = int(str(text).strip())
    except ValueError:
        v = None
    if v is None or not 1 <= v <= SENDER_MAX:
        raise SenderError(f"{src} '{text}': a sender id is a whole number in 1 .. {SENDER_MAX}")
    return v
