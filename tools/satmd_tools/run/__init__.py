"""Running closed-loop sweeps (satmd_tools/__init__.py lists the layers).

    runner       one sweep through a transport (in-process rig-emu, or LCM); load any run
    fastpath     one persistent `rig-emu serve` per process: a run's series over a pipe, no
                 files; batches of runs side by side in the worker's vector lanes
    multirun     many runs through workers (one per job process), analysed where they are
"""
