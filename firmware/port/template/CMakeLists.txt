# The template port: no-op implementation of satmd/port.h, linked with the
# app loop and the core to prove the contract is complete. Run as a test.
add_executable(satmd_port_template port_template.c)
target_link_libraries(satmd_port_template PRIVATE satmd_app satmd_core)
target_compile_options(satmd_port_template PRIVATE ${SATMD_CORE_C_FLAGS})
set_target_properties(satmd_port_template PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
  C_EXTENSIONS OFF)
add_test(NAME core.port_template COMMAND satmd_port_template)
set_tests_properties(core.port_template PROPERTIES LABELS core TIMEOUT 20)
