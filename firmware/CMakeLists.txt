# satmd firmware: the portable core (satmd_core), the loop body over the port
# contract (satmd_app), and the ports that exist in this tree.

set(SATMD_CORE_C_FLAGS
  -std=c99 -ffp-contract=off
  -Wall -Wextra -Wpedantic -Wdouble-promotion -Wconversion -Wshadow -Werror)

# The pure controller: laws, signal chain, filters, portable math. No I/O.
add_library(satmd_core STATIC
  core/src/ctl.c
  core/src/ctl_params.c
  core/src/ctl_filter.c
  core/src/ctl_math.c
  core/src/can_codec.c)
target_include_directories(satmd_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/core/include)
target_compile_options(satmd_core PRIVATE ${SATMD_CORE_C_FLAGS})
set_target_properties(satmd_core PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
# fabsf/sqrtf only, but some toolchains still need libm for them
if(UNIX AND NOT CMAKE_CROSSCOMPILING)
  target_link_libraries(satmd_core PUBLIC m)
endif()

# The loop body (tick -> params -> sample -> step -> command -> telemetry ->
# watchdog) over satmd/port.h. Ports that run their own loop can skip it;
# the functions of port.h are resolved at link time from the port.
add_library(satmd_app STATIC core/src/ctl_app.c)
target_link_libraries(satmd_app PUBLIC satmd_core)
target_compile_options(satmd_app PRIVATE ${SATMD_CORE_C_FLAGS})
set_target_properties(satmd_app PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)

# Host-side text form of the parameter table (satmd-ctrl, emulator).
add_subdirectory(host)

foreach(port linux template)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/port/${port}/CMakeLists.txt)
    add_subdirectory(port/${port})
  endif()
endforeach()
