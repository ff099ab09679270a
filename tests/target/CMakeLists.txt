# Golden vectors, host side. The Cortex-M4F side is built by mk/arm.mk; `make
# test-target` compares the two outputs byte for byte.
if(TARGET satmd_core AND TARGET satmd_app)
  add_executable(satmd-golden-host golden.c golden_vectors.c golden_sig.c golden_can.c golden_app.c
    golden_host.c)
  target_link_libraries(satmd-golden-host PRIVATE satmd_app satmd_core satmd_wire)
  target_compile_options(satmd-golden-host PRIVATE
    -std=c99 -ffp-contract=off -Wall -Wextra -Wdouble-promotion -Wshadow -Werror)
  set_target_properties(satmd-golden-host PROPERTIES C_STANDARD 99 C_EXTENSIONS OFF)
  # the harness at -O1 (the core and the app it links keep their -O3): at -O3 gcc inlined
  # and unrolled golden_text.h's line builders at every call, golden.c alone 6.7 s of CPU
  # (67 kB of code), 1.2 s at -O1. The same output bytes (checked with cmp): its float
  # arithmetic is IEEE single with -ffp-contract=off at any -O, as the target's -O2 image's.
  target_compile_options(satmd-golden-host PRIVATE $<$<CONFIG:Release>:-O1>)
  # the vectors' own expectations (every law switches, fail-safe entered and
  # left, rejections counted); bit identity with the target is test-target's job
  add_test(NAME golden_vectors_host COMMAND satmd-golden-host)
endif()

# the CAN frames of the hardware-in-the-loop replay (make test-target)
if(TARGET satmd_wire)
  add_executable(satmd-hil-frames hil_frames.c)
  target_link_libraries(satmd-hil-frames PRIVATE satmd_wire satmd_core)
  target_compile_options(satmd-hil-frames PRIVATE -std=c99 -Wall -Wextra -Werror)
endif()

# no circular calls between the C files of firmware/ and hostio/ (call_cycles.py: the
# host build's files through gcc's -fcallgraph-info; the Cortex-M images when built)
if(CMAKE_C_COMPILER_ID STREQUAL "GNU")
  find_package(Python3 COMPONENTS Interpreter QUIET)
  if(Python3_FOUND)
    add_test(NAME firmware.no_call_cycles
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/call_cycles.py ${CMAKE_BINARY_DIR})
    set_tests_properties(firmware.no_call_cycles PROPERTIES TIMEOUT 120)
  endif()
endif()
