# satmd host I/O: the Linux side of the wire for every satmd process (satmd-ctrl,
# rig-emu, satmd-logger): SocketCAN socket, LCM udpm receive path, clocks / loop
# timer / real-time set-up, loop statistics, SIGINT/SIGTERM handling.
if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux")
  message(STATUS "hostio: not Linux, satmd_hostio skipped")
  return()
endif()

add_library(satmd_hostio STATIC
  src/can_socket.c
  src/can_replay.c
  src/udpm_direct.c
  src/lcm_url.c
  src/rt_util.c
  src/loop_stats.c
  src/stop_signals.c)
target_include_directories(satmd_hostio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# no wire here: can_socket.h has its own frame type
target_link_libraries(satmd_hostio PRIVATE m)
target_compile_options(satmd_hostio PRIVATE -Wall -Wextra -Werror)
set_target_properties(satmd_hostio PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF
  POSITION_INDEPENDENT_CODE ON)

# satmd-logger: lcm-logger's file format, unbounded dispatch queue (no drops under load).
if(SATMD_HAVE_LCM AND TARGET satmd::lcm)
  add_executable(satmd-logger logger/satmd_logger.c)
  target_compile_options(satmd-logger PRIVATE -Wall -Wextra -Werror)
  target_link_libraries(satmd-logger PRIVATE satmd::lcm satmd_hostio)
endif()

# satmd-stall-probe: the stalls of one CPU that a loop on it did not cause (the LCM
# real-time tests tell the machine's stalls from the loop's with it).
add_executable(satmd-stall-probe probe/satmd_stall_probe.c)
target_compile_options(satmd-stall-probe PRIVATE -Wall -Wextra -Werror)
set_target_properties(satmd-stall-probe PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
