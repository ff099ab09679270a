# The wire of msgs/satmd.dbc in C, built like the core (satmd_core_library).
#   satmd_wire_db   satmd/can_wire_db.h, generated from the DBC (tools/satmd_tools/bus/gen_wire.py,
#                   the Python codec's reader): identifiers, enums, database rows, every
#                   signal's place and scaling; an interface library (its include dirs)
#   satmd_wire      the CAN codec and the sequence window (satmd/seq_window.h): pure C99,
#                   no I/O, no dependency on the controller; shared by satmd-ctrl (LCM and
#                   CAN), rig-emu, the Cortex-M port and the golden vectors
#   satmd_can_node  the controller's CAN node over it (receive, parameters, telemetry),
#                   shared by the Linux CAN transport and the STM32 port
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(_db_h ${_gen}/satmd/can_wire_db.h)
add_custom_command(OUTPUT ${_db_h}
  COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/tools/satmd_tools/bus/gen_wire.py
          ${PROJECT_SOURCE_DIR}/msgs/satmd.dbc ${_db_h}
  DEPENDS ${PROJECT_SOURCE_DIR}/msgs/satmd.dbc ${PROJECT_SOURCE_DIR}/tools/satmd_tools/bus/gen_wire.py
          ${PROJECT_SOURCE_DIR}/tools/satmd_tools/bus/can_wire.py
  COMMENT "msgs/satmd.dbc -> satmd/can_wire_db.h" VERBATIM)
add_custom_target(satmd_wire_db_gen DEPENDS ${_db_h})
add_library(satmd_wire_db INTERFACE)
target_include_directories(satmd_wire_db INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include ${_gen})
add_dependencies(satmd_wire_db satmd_wire_db_gen)

satmd_core_library(satmd_wire
  src/can_codec.c
  src/can_db.c
  src/can_rx.c
  src/seq_window.c)
target_link_libraries(satmd_wire PUBLIC satmd_wire_db)

if(TARGET satmd_core AND TARGET satmd_app)
  satmd_core_library(satmd_can_node src/can_node.c)
  target_link_libraries(satmd_can_node PUBLIC satmd_wire satmd_app satmd_core)
endif()
