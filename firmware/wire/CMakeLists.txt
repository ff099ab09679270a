# The wire of msgs/satmd.dbc in C: the CAN codec (satmd_wire, pure C99, no I/O, no
# dependency on the controller) shared by satmd-ctrl, rig-emu, the Cortex-M port and
# the golden vectors.
add_library(satmd_wire STATIC
  src/can_codec.c
  src/can_rx.c)
target_include_directories(satmd_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(satmd_wire PRIVATE ${SATMD_CORE_C_FLAGS})
set_target_properties(satmd_wire PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
if(UNIX AND NOT CMAKE_CROSSCOMPILING)
  target_link_libraries(satmd_wire PUBLIC m)
endif()

# The controller's CAN node over the codec (receive, parameters, telemetry): shared
# by the Linux CAN transport and the STM32 port. Needs the core's types (satmd/ctl.h).
if(TARGET satmd_core)
  add_library(satmd_can_node STATIC src/can_node.c)
  target_link_libraries(satmd_can_node PUBLIC satmd_wire satmd_core)
  target_compile_options(satmd_can_node PRIVATE ${SATMD_CORE_C_FLAGS})
  set_target_properties(satmd_can_node PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
    C_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
endif()
