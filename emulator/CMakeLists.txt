# satmd emulator: the rig's physics (library satmd_emu) and its CLI (rig-emu).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

if(NOT TARGET satmd_core)
  message(WARNING "emulator: firmware core target satmd_core not found; rig-emu is not built")
  return()
endif()

set(SATMD_EMU_WARNINGS -Wall -Wextra -Wpedantic -Wshadow)

add_library(satmd_emu STATIC
  src/params.cpp
  src/config.cpp
  src/physics.cpp
  src/mr_damper.cpp
  src/excitation.cpp
  src/excitation_config.cpp
  src/force_file.cpp
  src/sensors.cpp
  src/sim.cpp
  src/sim_batch.cpp
  src/sim_batch_avx2.cpp
  src/sweep_indices.cpp
  src/npy.cpp
  src/link_inproc.cpp
  src/progress.cpp)
target_include_directories(satmd_emu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(satmd_emu PUBLIC Eigen3::Eigen satmd_core PRIVATE satmd_param_text tomlplusplus::tomlplusplus)
target_compile_options(satmd_emu PRIVATE ${SATMD_EMU_WARNINGS} $<$<CONFIG:Release>:-O3>)
# the lanes of simulate_batch: bit-identical to the scalar integrator, so no fused
# multiply-add anywhere in them; the AVX2 copy is chosen at run time (sim_batch.cpp)
set_source_files_properties(src/sim_batch.cpp PROPERTIES COMPILE_OPTIONS "-ffp-contract=off;-Wno-psabi")
# the analysis's FFT: vectorised loops (-O3), an AVX2 clone chosen at run time that gives
# the baseline's bits (no fused multiply-add)
set_source_files_properties(src/sweep_indices.cpp PROPERTIES COMPILE_OPTIONS "-O3;-ffp-contract=off;-Wno-psabi")
# the sensors' normal draws: a block of the generator's words in vector operations, an AVX2
# clone chosen at run time that gives the baseline's bits
set_source_files_properties(src/sensors.cpp PROPERTIES COMPILE_OPTIONS "-Wno-psabi")
set_source_files_properties(src/sim_batch_avx2.cpp PROPERTIES COMPILE_OPTIONS "-mavx2;-ffp-contract=off")
set_target_properties(satmd_emu PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)

add_executable(rig-emu src/main.cpp src/serve.cpp)
target_link_libraries(rig-emu PRIVATE satmd_emu satmd_param_text CLI11::CLI11 nlohmann_json::nlohmann_json)
target_compile_options(rig-emu PRIVATE ${SATMD_EMU_WARNINGS})

# LCM transport: --transport lcm, --lcm-log, rig_truth/run_info publishing.
if(SATMD_HAVE_LCM AND TARGET satmd_lcmtypes_cpp)
  target_sources(satmd_emu PRIVATE src/transport_lcm.cpp)
  target_link_libraries(satmd_emu PUBLIC satmd_lcmtypes_cpp PRIVATE satmd_hostio)
  target_compile_definitions(satmd_emu PUBLIC SATMD_HAVE_LCM=1)
  target_sources(satmd_emu PRIVATE src/lcm_bus.cpp)
endif()

# SocketCAN transport: rig-emu run --can IFACE / --transport can-inproc.
if(CMAKE_SYSTEM_NAME STREQUAL "Linux")
  target_sources(satmd_emu PRIVATE src/transport_can.cpp)
  target_link_libraries(satmd_emu PRIVATE satmd_wire satmd_hostio)
  target_compile_definitions(satmd_emu PUBLIC SATMD_HAVE_CAN=1)
  target_sources(satmd_emu PRIVATE src/can_bus.cpp)
endif()

# make bench: wall time of reference sweeps (prints, asserts nothing)
add_executable(emu-bench bench/emu_bench.cpp)
target_link_libraries(emu-bench PRIVATE satmd_emu)
