# libFuzzer targets, built only in the clang build that tests/fuzz/build.sh makes
# (ROOMCAST_FUZZ=ON: the whole tree compiled with -fsanitize=address,undefined and
# -fsanitize=fuzzer-no-link; these programs link libFuzzer's main). See README.md.
set(ROOMCAST_FUZZ_TARGETS frame_decoder room_config editor_core http_request)
foreach(t IN LISTS ROOMCAST_FUZZ_TARGETS)
  add_executable(fuzz_${t} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${t}.cpp)
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(fuzz_${t} PRIVATE ROOMCAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endforeach()
target_link_libraries(fuzz_frame_decoder PRIVATE roomcast_common)
target_link_libraries(fuzz_room_config PRIVATE roomcast_common)
target_link_libraries(fuzz_editor_core PRIVATE roomcast_editor roomcast_input)
target_link_libraries(fuzz_http_request PRIVATE roomcast_http)
