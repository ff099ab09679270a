# Direct reading of an LCM udpm group's socket (satmd-ctrl, satmd-logger, rig-emu).
add_library(satmd_udpm STATIC udpm_direct.c)
target_include_directories(satmd_udpm PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(satmd_udpm PRIVATE -Wall -Wextra -Werror)

# satmd-ctrl: the firmware core as a Linux process with an LCM transport.
# Needs the core library (satmd_core) and the generated LCM types (msgs/).
if(NOT SATMD_HAVE_LCM OR NOT TARGET satmd_lcmtypes)
  message(STATUS "firmware/port/linux: LCM not available, satmd-ctrl skipped")
  return()
endif()
if(NOT TARGET satmd_core)
  message(STATUS "firmware/port/linux: satmd_core not defined yet, satmd-ctrl skipped")
  return()
endif()

add_executable(satmd-ctrl satmd_ctrl.c ctrl_config.c loop_stats.c rt_util.c can_port.c can_socket.c)
target_compile_options(satmd-ctrl PRIVATE -Wall -Wextra -Werror)
target_link_libraries(satmd-ctrl PRIVATE satmd_app satmd_param_text satmd_core satmd_lcmtypes satmd_udpm m)

# satmd-logger: lcm-logger's file format, unbounded dispatch queue (no drops under load).
add_executable(satmd-logger satmd_logger.c)
target_compile_options(satmd-logger PRIVATE -Wall -Wextra -Werror)
target_link_libraries(satmd-logger PRIVATE satmd::lcm satmd_udpm)
