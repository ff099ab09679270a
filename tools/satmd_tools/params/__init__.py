"""What the programs say about their parameters (satmd_tools/__init__.py lists the layers).

    paramtable   the controller's parameter table, read from satmd-ctrl (or rig-emu)
    emu          rig-emu's parameters and models
    opreq        an operator's config / set request, for LCM and CAN alike
    sender       the sender id of an operator's requests
    ctrl_store   the controller's stored configuration block
"""
