"""Two models' FRM curves as a DataFrame and a PDF figure (tests/python/test_frm_curves.py runs it).
    .venv/bin/python examples/frm_curves.py [OUT_DIR]     # ~5 s: two 200 s sweeps"""
import sys; sys.path.insert(0, __file__.rsplit("/", 2)[0] + "/tools")  # the checkout's satmd_tools
from satmd_tools import api
from satmd_tools.analysis import plot
out = sys.argv[1] if len(sys.argv) > 1 else "out"
runs = [api.evaluate("ref-op"), api.evaluate("fw-davbg", tmd__beta=0.87, label="fw-davbg, β 0.87")]
df = api.frames(runs)                       # model, r, f_hz, H, coherence: one row per bin
df.to_csv(f"{out}/frm_curves.csv", index=False)
print(df[df.r.between(0.5, 1.5)].groupby("model").H.max(), "\nwrote", plot.frm_figure([r.frm for r in runs], f"{out}/frm_curves.pdf"))
