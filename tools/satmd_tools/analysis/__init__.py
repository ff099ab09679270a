"""A run's data and what is computed from it (satmd_tools/__init__.py lists the layers).

    frm          Welch H1 frequency-response estimate, normalisation, I1/I2, RMS helpers
    curves       the FRM curve as a table (FrmCurve; CSV / Parquet)
    reference    the thesis table (docs/physics.md, reference results) and its ordering
    logcheck     type and range of a run file's fields; completeness; the band a partial run covers
    rundata      a run's columns and the rig-emu .npy + .json pair
    eventlog, truthseries   an lcm-logger file's records, checked; the series from its batches
    lcmlog       an lcm-logger log <-> RunData; the LCM types
    excited      which indices a run's excitation supports; a stepped sine's H per dwell
    indices      the index dict of one run that every path shares (summarise)
    paramspans   the controller's parameters in force over a run, span by span
    compact      run-all --compact: curves as CSV, logs as .lcm.gz
    figures, plot   the project's figure style and labels; the FRM comparison plot
"""
