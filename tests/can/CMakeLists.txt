# CAN codec as a shared library, so tests/python/test_can_codec.py can drive the
# very same C source through ctypes against cantools and msgs/satmd.dbc.
add_library(satmd_can_codec_shared SHARED
  ${PROJECT_SOURCE_DIR}/firmware/wire/src/can_codec.c
  ${PROJECT_SOURCE_DIR}/firmware/wire/src/can_rx.c)
target_include_directories(satmd_can_codec_shared PRIVATE ${PROJECT_SOURCE_DIR}/firmware/wire/include)
target_compile_options(satmd_can_codec_shared PRIVATE
  -std=c99 -ffp-contract=off -Wall -Wextra -Wpedantic -Wdouble-promotion -Wconversion -Wshadow -Werror)
set_target_properties(satmd_can_codec_shared PROPERTIES
  OUTPUT_NAME satmd_can_codec LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib C_STANDARD 99)
