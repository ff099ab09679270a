# libFuzzer harnesses (clang): configured only with -DSATMD_FUZZ=ON (make fuzz / the smoke
# runs of make test build them in build-fuzz/ with clang, ASan and UBSan).
if(NOT SATMD_FUZZ)
  return()
endif()
if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SATMD_FUZZ needs clang (libFuzzer): configure with CC=clang-14 CXX=clang++-14")
endif()

function(satmd_fuzzer name)
  add_executable(${name} ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

satmd_fuzzer(fuzz_can_node fuzz_can_node.c)
target_link_libraries(fuzz_can_node PRIVATE satmd_can_node satmd_core satmd_wire m)

satmd_fuzzer(fuzz_param_text fuzz_param_text.c)
target_link_libraries(fuzz_param_text PRIVATE satmd_param_text satmd_core m)

if(TARGET satmd_lcmtypes AND TARGET satmd_hostio)
  satmd_fuzzer(fuzz_lcm fuzz_lcm.c ${PROJECT_SOURCE_DIR}/firmware/port/linux/ctrl_lcm_params.c
    ${PROJECT_SOURCE_DIR}/firmware/port/linux/ctrl_loop.c ${PROJECT_SOURCE_DIR}/firmware/port/linux/ctrl_opts.c
    ${PROJECT_SOURCE_DIR}/firmware/port/linux/ctrl_config.c ${PROJECT_SOURCE_DIR}/firmware/port/linux/ctrl_cfgfile.c
    ${PROJECT_SOURCE_DIR}/firmware/port/linux/ctrl_notify.c)
  target_include_directories(fuzz_lcm PRIVATE ${PROJECT_SOURCE_DIR}/firmware/port/linux)
  target_link_libraries(fuzz_lcm PRIVATE satmd_app satmd_param_text satmd_core satmd_wire satmd_lcmtypes satmd_hostio m)
endif()

if(TARGET satmd_emu)
  satmd_fuzzer(fuzz_emu_params fuzz_emu_params.cpp)
  target_link_libraries(fuzz_emu_params PRIVATE satmd_emu)
endif()

add_executable(fuzz_seeds fuzz_seeds.c)
target_link_libraries(fuzz_seeds PRIVATE satmd_wire satmd_core satmd_lcmtypes m)
