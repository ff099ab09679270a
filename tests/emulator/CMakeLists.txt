# Emulator tests (GoogleTest): physics, parameters, sensors, CLI.
if(NOT TARGET satmd_emu)
  return()
endif()
find_package(GTest REQUIRED)

set(_emu_test_files
  test_params.cpp
  test_physics.cpp
  test_sensors.cpp
  test_sim.cpp
  test_rt_loop.cpp
  test_excitation.cpp
  test_mr_damper.cpp
  test_exp_lanes.cpp
  test_sweep_indices.cpp)
# Test code only, built as one translation unit at -O1 (the library under test keeps its own
# -O3): each test file instantiated gtest, Eigen and the physics' header code again, 45 s of
# CPU at -O3 as 8 files, 12 s as one file at -O1 (clean build, gcc 12). Every case still runs;
# a test file's file-local helpers must have names of their own (one TU: no two alike).
# The results do not depend on -O: no -ffast-math, and no FMA on the baseline x86-64 target.
# The unit is <build>/tests/emulator/emu_tests_unit.cpp (satmd_unit_file: the root
# CMakeLists.txt).
list(TRANSFORM _emu_test_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/)
satmd_unit_file(${CMAKE_CURRENT_BINARY_DIR}/emu_tests_unit.cpp ${_emu_test_files})
add_executable(emu_tests ${CMAKE_CURRENT_BINARY_DIR}/emu_tests_unit.cpp)
target_link_libraries(emu_tests PRIVATE satmd_emu GTest::gtest_main)
# the transports' shared real-time loop is a private header of the emulator
target_include_directories(emu_tests PRIVATE ${PROJECT_SOURCE_DIR}/emulator/src)
target_compile_options(emu_tests PRIVATE -Wall -Wextra)
target_compile_options(emu_tests PRIVATE $<$<CONFIG:Release>:-O1>)
include(GoogleTest)
gtest_discover_tests(emu_tests PROPERTIES LABELS emulator)

if(TARGET satmd-ctrl)
  add_test(NAME emu_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:rig-emu> $<TARGET_FILE:satmd-ctrl>)
else()
  add_test(NAME emu_cli COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:rig-emu>)
endif()
set_tests_properties(emu_cli PROPERTIES LABELS emulator)

# The thesis table is checked once, by tests/python/test_reference.py (make test).
