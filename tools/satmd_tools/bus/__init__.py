"""The buses, LCM and CAN (satmd_tools/__init__.py lists the layers).

    can_wire     the CAN database (msgs/satmd.dbc): frames, signals, packing
    gen_wire     the C codec's database generated from it (run by the build, by path)
    lcm_url      an LCM URL checked before liblcm sees it
    lcm_netns    a private network namespace with multicast on lo
    launcher     the closed loop's three processes: started, torn down, none left
    lcm_run      the closed loop over LCM (lockstep or real time) in a private namespace
    lcm_transport   runner's LCM transport: one sweep through lcm_run, its log read back
    lcm_flood    a real-time loop under a flood of operator requests
"""
