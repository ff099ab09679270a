# Host side of the core: the parameter table as text (KEY=VALUE, key=value
# lines, JSON). Linked by satmd-ctrl and the emulator; nothing from a port.
add_library(satmd_param_text STATIC src/param_text.c)
target_include_directories(satmd_param_text PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(satmd_param_text PUBLIC satmd_core)
target_compile_options(satmd_param_text PRIVATE ${SATMD_CORE_C_FLAGS})
set_target_properties(satmd_param_text PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF POSITION_INDEPENDENT_CODE ON)
