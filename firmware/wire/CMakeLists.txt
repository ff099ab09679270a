# The wire of msgs/satmd.dbc in C, built like the core (satmd_core_library).
#   satmd_wire      the CAN codec and the sequence window (satmd/seq_window.h): pure C99,
#                   no I/O, no dependency on the controller; shared by satmd-ctrl (LCM and
#                   CAN), rig-emu, the Cortex-M port and the golden vectors
#   satmd_can_node  the controller's CAN node over it (receive, parameters, telemetry),
#                   shared by the Linux CAN transport and the STM32 port
satmd_core_library(satmd_wire
  src/can_codec.c
  src/can_db.c
  src/can_rx.c
  src/seq_window.c)
target_include_directories(satmd_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)

if(TARGET satmd_core)
  satmd_core_library(satmd_can_node src/can_node.c)
  target_link_libraries(satmd_can_node PUBLIC satmd_wire satmd_core)
endif()
