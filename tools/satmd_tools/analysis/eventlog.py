"""Reading an lcm-logger file without liblcm's reader (which crashes on a corrupt length).

A record: sync word 0xEDA1DA01, event number int64, timestamp int64 [us], channel length
int32, data length int32 (big-endian), the channel name, the data. Every length is checked
against the file first: a record that does not fit, or that another record (or the end)
does not follow, is corrupt; reading resumes at the next sync word, the bytes skipped
counted. A last record cut short ends the log (counted as truncated).
"""

from __future__ import annotations

import struct

SYNC = b"\xed\xa1\xda\x01"
_HDR = struct.Struct(">4sqqii")
CHANNEL_MAX = 255   # liblcm's limit is 63; a longer name is not a record


def _fits(buf, pos, clen, dlen) -> int:
    """End of the record at pos, or -1 if its lengths do not fit the file or it is not
    followed by a record or the end."""
    end = pos + _HDR.size + clen + dlen
    if not (0 < clen <= CHANNEL_MAX and dlen >= 0) or end > len(buf):
        return -1
    return end if end == len(buf) or buf[end:end + 4] == SYNC else -1


def events(path: str, counts: dict):
    """(channel, data bytes) of each record; counts["corrupt_bytes"], ["corrupt_records"],
    ["truncated"] say what could not be read."""
    with open(path, "rb") as fh:
        buf = fh.read()
    pos, n = 0, len(buf)
    while pos + _HDR.size <= n:
        sync, _, _, clen, dlen = _HDR.unpack_from(buf, pos)
        end = _fits(buf, pos, clen, dlen) if sync == SYNC else -1
        if end < 0:
            nxt = buf.find(SYNC, pos + 1)
            if nxt < 0 and sync == SYNC:
                counts["truncated"] = (f"the last record at byte {pos} claims {clen} + {dlen} "
                                       f"bytes, {n - pos - _HDR.size} are left")
                return
            skip = (nxt if nxt >= 0 else n) - pos
            counts["corrupt_records"] = counts.get("corrupt_records", 0) + 1
            counts["corrupt_bytes"] = counts.get("corrupt_bytes", 0) + skip
            pos += skip
            continue
        start = pos + _HDR.size
        yield buf[start:start + clen].decode("utf-8", "replace"), buf[start + clen:end]
        pos = end
    if pos < n:
        counts["truncated"] = f"{n - pos} bytes after the last record, less than a header"
