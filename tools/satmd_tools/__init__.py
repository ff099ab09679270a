"""satmd analysis tools: FRM estimation, performance indices, plots, sweeps and the CLI.

Modules:
    frm        Welch H1 frequency-response estimate, normalisation, I1/I2 indices, RMS helpers
    reference  the thesis table (rig-model.md section 5) and its ordering
    rundata    loading a run (rig-emu .npy + .json pair, or an lcm-logger log)
    runner     running sweeps through a transport (in-process rig-emu, or LCM)
    plot       FRM comparison plot (PNG)
    cli        ./satmd
    bench      make bench
"""

__all__ = ["frm", "reference", "rundata", "runner", "plot", "cli", "bench"]
