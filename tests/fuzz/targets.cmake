# The libFuzzer targets (fuzz_NAME.cpp in this folder, seed corpus corpus/NAME/): one list for
# the clang build that makes them (CMakeLists.txt here, custom target roomcast_fuzz_targets,
# which build.sh builds) and for the CTest entries fuzz.NAME (tests/CMakeLists.txt).
set(ROOMCAST_FUZZ_TARGETS
    frame_decoder
    room_config
    editor_core
    framed_connection
    editor_link
    jpeg_header
    paired_devices
    worker_messages
    http_request)
