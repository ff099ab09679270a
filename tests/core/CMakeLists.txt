# Firmware core unit tests (cmocka). Fast: each runs in well under a second.
find_package(cmocka CONFIG QUIET)
find_path(SATMD_CMOCKA_INCLUDE cmocka.h)
find_library(SATMD_CMOCKA_LIB cmocka)
if(NOT SATMD_CMOCKA_INCLUDE OR NOT SATMD_CMOCKA_LIB)
  message(WARNING "cmocka not found: firmware core tests are not built")
  return()
endif()

file(GLOB _core_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(_src ${_core_tests})
  get_filename_component(t ${_src} NAME_WE)
  string(REGEX REPLACE "^test_" "" t ${t})
  add_executable(test_core_${t} test_${t}.c)
  target_include_directories(test_core_${t} PRIVATE ${SATMD_CMOCKA_INCLUDE})
  target_link_libraries(test_core_${t} PRIVATE satmd_app satmd_core ${SATMD_CMOCKA_LIB} m)
  target_compile_options(test_core_${t} PRIVATE -Wall -Wextra -Werror)
  add_test(NAME core.${t} COMMAND test_core_${t})
  set_tests_properties(core.${t} PROPERTIES TIMEOUT 20 LABELS core)
endforeach()

# benchmark (make bench-core / make bench): figures only, not a test
add_executable(bench_core bench_core.c)
target_link_libraries(bench_core PRIVATE satmd_core m)
