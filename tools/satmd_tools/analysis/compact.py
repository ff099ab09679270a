"""run-all --compact (what `make run` uses): out/ small enough to keep and share (~32 MB
instead of ~450 MB). Kept: indices.json, frm.png, every <model>.json and each model's FRM
curve as <model>.frm.csv; the logs of --keep-logs (default fw-davbg) gzipped as
<model>.lcm.gz (`./satmd analyze` reads it, to the last digit); the other logs and every
.npy dropped (`./satmd eval --model M --transport lcm --keep DIR` reproduces them).
"""

from __future__ import annotations

import gzip
import os
import shutil

DEFAULT_KEEP_LOGS = ("fw-davbg",)


def gzip_file(path: str, level: int = 6) -> str:
    """path -> path.gz (written to a temporary name, then renamed); the original removed."""
    out = path + ".gz"
    with open(path, "rb") as src, gzip.open(out + ".tmp", "wb", compresslevel=level) as dst:
        shutil.copyfileobj(src, dst, 1 << 20)
    os.replace(out + ".tmp", out)
    os.remove(path)
    return out


def compact(out_dir: str, results: list, keep_logs=DEFAULT_KEEP_LOGS) -> dict:
    """Apply the rules above to out_dir after run-all; returns {"kept": [...],
    "compressed": [...], "dropped": [...], "bytes": total size of out_dir after}."""
    from .curves import write
    done = {"kept": [], "compressed": [], "dropped": []}
    for d in results:
        model = d.get("model")
        if d.get("_frm") is not None:
            done["kept"].append(write(d["_frm"], os.path.join(out_dir, f"{model}.frm.csv")))
        npy = os.path.join(out_dir, f"{model}.npy")
        if os.path.exists(npy):
            os.remove(npy)
            done["dropped"].append(npy)
        log = os.path.join(out_dir, f"{model}.lcm")
        if os.path.exists(log):
            if model in keep_logs:
                done["compressed"].append(gzip_file(log))
            else:
                os.remove(log)
                done["dropped"].append(log)
    done["bytes"] = sum(os.path.getsize(os.path.join(out_dir, f)) for f in os.listdir(out_dir)
                        if os.path.isfile(os.path.join(out_dir, f)))
    return done


def open_log(path: str):
    """A context manager giving a readable .lcm path for path (.lcm or .lcm.gz: then a
    decompressed temporary copy, removed afterwards)."""
    import contextlib
    import tempfile

    @contextlib.contextmanager
    def _cm():
        if not path.endswith(".gz"):
            yield path
            return
        with tempfile.TemporaryDirectory(prefix="satmd-lcmgz-") as tmp:
            plain = os.path.join(tmp, os.path.basename(path)[:-3])
            try:
                with gzip.open(path, "rb") as src, open(plain, "wb") as dst:
                    shutil.copyfileobj(src, dst, 1 << 20)
            except (OSError, EOFError) as e:
                from .rundata import RunDataError
                raise RunDataError(f"cannot read '{path}' as a gzip-compressed LCM log: "
                                   f"{e}") from None
            yield plain
    return _cm()
