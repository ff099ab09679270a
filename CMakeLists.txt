cmake_minimum_required(VERSION 3.20)
project(satmd VERSION 0.1.0 LANGUAGES C CXX)

# The front door is the top-level Makefile; this builds every host artefact into build/.
set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Pinned LCM from the project venv (lcm==1.5.3 wheel): the Makefile passes its prefix.
set(SATMD_LCM_PREFIX "" CACHE PATH "site-packages dir of the lcm==1.5.3 wheel")

# Sanitized builds (make test's sanitizer pass, make fuzz): every target instrumented.
set(SATMD_SANITIZE "" CACHE STRING "-fsanitize= list for every target, e.g. address,undefined")
option(SATMD_FUZZ "build the libFuzzer harnesses of tests/fuzz (clang)" OFF)
if(SATMD_SANITIZE)
  add_compile_options(-fsanitize=${SATMD_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${SATMD_SANITIZE})
endif()
if(SATMD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

enable_testing()

foreach(sub msgs firmware hostio emulator tests)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()

# The Release build's glue, which no loop spends its time in, not at -O3: the command line
# (main.cpp: CLI11 and nlohmann-json, every option of the transports too; `rig-emu run` calls
# simulate() of sim.cpp) at -O0, 15.8 -> 10.8 s of CPU (gcc 12, loaded machine); the
# force-file reader, the parameter table and its TOML reader (params.cpp) and the worker's
# request and answer code (serve.cpp: JSON in and out, once per run; the runs, the lanes and
# the analysis are sim*.cpp and sweep_indices.cpp at -O3) at -O1: serve.cpp 13.6 -> 8.6 s.
# Not the transports (their TUs inline the real-time loop), config.cpp
# (DamperConfig::request_N) nor excitation_config.cpp (the random force's FFT).
if(NOT SATMD_SANITIZE AND CMAKE_BUILD_TYPE STREQUAL "Release" AND TARGET satmd_emu)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/emulator/src/main.cpp
               DIRECTORY emulator APPEND PROPERTY COMPILE_OPTIONS -O0)
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/emulator/src/force_file.cpp
               ${CMAKE_CURRENT_SOURCE_DIR}/emulator/src/params.cpp
               ${CMAKE_CURRENT_SOURCE_DIR}/emulator/src/serve.cpp
               DIRECTORY emulator APPEND PROPERTY COMPILE_OPTIONS -O1)
endif()

# The sanitizer build (build-fuzz: make test-sanitize, make test-fuzz, make fuzz) compiles what
# its tests run, and cheaply (mk/fuzz.mk configures it at -O1 with line tables only, enough for
# ASan/UBSan reports with file:line): no benchmark (emu-bench, bench_core) and no Java jar
# (lcm-spy's, built in build/), and the emulator's glue code, which no loop spends its time
# in (command lines, configuration files, transports: the integrator, the models and the
# lanes keep -O1), at -O0. Not emu_tests: its cases instantiate the physics' header code
# (at -O0 the sanitized Physics.* cases took 10-55 s each on a loaded machine). Every check
# stays: the instrumentation is the same at any -O (at -O0 fewer checks are optimised away).
# The CLI11 / nlohmann-json / toml++ heavy glue took most of the compile time at -O2 -g:
# transport_can.cpp alone 23 s of CPU, 7 s at -O0 with line tables (clang-14).
if(SATMD_SANITIZE)
  foreach(t emu-bench bench_core satmd_lcm_jar)
    if(TARGET ${t})
      set_target_properties(${t} PROPERTIES EXCLUDE_FROM_ALL ON)
    endif()
  endforeach()
  if(TARGET satmd_emu)
    set(_glue main serve transport_can transport_lcm config params excitation_config
        force_file lcm_bus can_bus progress npy)
    list(TRANSFORM _glue PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/emulator/src/)
    list(TRANSFORM _glue APPEND .cpp)
    set_property(SOURCE ${_glue} DIRECTORY emulator APPEND PROPERTY COMPILE_OPTIONS -O0)
    # the vector lanes (the fast path's batches, rig-emu serve) run in no test of this build
    # (CTest, test_sanitized_loop, the fuzz harnesses): instrumented as everything is, at -O0
    # (sim_batch.cpp 16 -> 6 s of CPU, sim_batch_avx2.cpp 12 -> 4 s with clang-14)
    set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/emulator/src/sim_batch.cpp
                 ${CMAKE_CURRENT_SOURCE_DIR}/emulator/src/sim_batch_avx2.cpp
                 DIRECTORY emulator APPEND PROPERTY COMPILE_OPTIONS -O0)
  endif()
endif()

# SATMD_FUZZ puts libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link: edge
# counters and a call on every comparison) on every target, for the libraries the harnesses
# fuzz. The test programs and the executables no harness links are not fuzzed: their own
# code without it (ASan and UBSan stay). emu_tests' sanitized cases ran 40 % faster
# (Physics.ConvergedInStepSize, Excitation.RandomForceHasItsRmsAndBand, Detune.*: 12.8 ->
# 7.7 s of CPU).
if(SATMD_FUZZ)
  set(_unfuzzed rig-emu satmd-ctrl satmd-logger)
  foreach(d tests/core tests/boards tests/can tests/target tests/emulator)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
      get_property(_t DIRECTORY ${d} PROPERTY BUILDSYSTEM_TARGETS)
      list(APPEND _unfuzzed ${_t})
    endif()
  endforeach()
  foreach(t ${_unfuzzed})
    if(TARGET ${t})
      get_target_property(_type ${t} TYPE)
      if(_type STREQUAL "EXECUTABLE")
        target_compile_options(${t} PRIVATE -fno-sanitize=fuzzer-no-link)
      endif()
    endif()
  endforeach()
endif()
