# satmd-ctrl: the firmware core as a Linux process with an LCM or SocketCAN transport.
# Needs the core library (satmd_core), the generated LCM types (msgs/) and the host
# I/O library (hostio/).
if(NOT SATMD_HAVE_LCM OR NOT TARGET satmd_lcmtypes)
  message(STATUS "firmware/port/linux: LCM not available, satmd-ctrl skipped")
  return()
endif()
if(NOT TARGET satmd_core)
  message(STATUS "firmware/port/linux: satmd_core not defined yet, satmd-ctrl skipped")
  return()
endif()

add_executable(satmd-ctrl satmd_ctrl.c ctrl_opts.c ctrl_loop.c ctrl_port.c
  ctrl_lcm.c ctrl_lcm_params.c ctrl_lcm_req.c ctrl_config.c ctrl_cfgfile.c ctrl_notify.c ctrl_can.c)
target_compile_options(satmd-ctrl PRIVATE -Wall -Wextra -Werror)
target_link_libraries(satmd-ctrl PRIVATE satmd_app satmd_can_node satmd_param_text satmd_core
  satmd_wire satmd_lcmtypes satmd_hostio m)
