# Tests may use everything. Layout:
#   unit/<area>/test_*.cpp   one GoogleTest program per file, linked to roomcast_<area>
#   integration/*.sh         shell tests (get ROOMCAST_BIN_DIR, ROOMCAST_SOURCE_DIR); lib.sh
#                            is their shared set-up, sourced, not a test
#   eval/*.cpp               the roomcast-eval program (one subcommand per file)
#   bench/*.cpp              Google Benchmark programs (measure, never assert a time)
#   style/*.sh               checks on the sources themselves (clang-format)
# Every test may exit 77 to report a skip (missing hardware or data).

include(GoogleTest)

set(ROOMCAST_ALL_LIBS roomcast_common roomcast_tracking roomcast_headpose roomcast_worker
    roomcast_editor roomcast_input roomcast_http roomcast_recording roomcast_output roomcast_editor_app
    roomcast_motion roomcast_motion_opencv roomcast_imu roomcast_handheld)
# Beyond roomcast_<area>, what an area's unit tests use: the motion tests make their images
# with OpenCV and hand them over through the engine's adapter, so do the handheld's.
set(ROOMCAST_UNIT_EXTRA_LIBS_motion roomcast_motion_opencv)
set(ROOMCAST_UNIT_EXTRA_LIBS_handheld roomcast_motion_opencv)
# test_model_learning runs the editor's ModelLearner on the worker's samples.
set(ROOMCAST_UNIT_EXTRA_LIBS_worker roomcast_editor)
# The output tests decode what the encoder made with libavcodec's own H.264 decoder.
set(ROOMCAST_UNIT_EXTRA_LIBS_output PkgConfig::LIBAV)

set(ROOMCAST_TEST_ENV
  "ROOMCAST_BIN_DIR=${CMAKE_BINARY_DIR}/bin"
  "ROOMCAST_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
  "ROOMCAST_SHARED_DIR=${CMAKE_SOURCE_DIR}/../shared")

file(GLOB ROOMCAST_UNIT_AREAS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/unit/*)
foreach(area_dir IN LISTS ROOMCAST_UNIT_AREAS)
  if(NOT IS_DIRECTORY ${area_dir})
    continue()
  endif()
  get_filename_component(area ${area_dir} NAME)
  if(NOT TARGET roomcast_${area})
    message(FATAL_ERROR "tests/unit/${area}: no library roomcast_${area} to test")
  endif()
  file(GLOB area_tests CONFIGURE_DEPENDS ${area_dir}/test_*.cpp)
  foreach(test_src IN LISTS area_tests)
    get_filename_component(test_name ${test_src} NAME_WE)
    set(exe unit_${area}_${test_name})
    add_executable(${exe} ${test_src})
    target_link_libraries(${exe} PRIVATE roomcast_${area} ${ROOMCAST_UNIT_EXTRA_LIBS_${area}}
                                         roomcast_common nlohmann_json::nlohmann_json GTest::gtest
                                         GTest::gtest_main GTest::gmock)
    # A library may let its own unit tests include its internal headers (roomcast_<area>_internal).
    if(TARGET roomcast_${area}_internal)
      target_link_libraries(${exe} PRIVATE roomcast_${area}_internal)
    endif()
    target_compile_definitions(${exe} PRIVATE ROOMCAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
    list(APPEND ROOMCAST_UNIT_EXES ${exe})
    # One CTest test per GoogleTest case (unit.<area>.<file>.<Suite>.<Case>), listed when
    # CTest runs, so a GTEST_SKIP() shows as skipped, not passed; a program may also exit 77.
    gtest_discover_tests(${exe}
      TEST_PREFIX "unit.${area}.${test_name}."
      DISCOVERY_MODE PRE_TEST
      DISCOVERY_TIMEOUT 60
      PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" SKIP_RETURN_CODE 77 TIMEOUT 300
                 LABELS unit)
  endforeach()
endforeach()

# The kernel and portable-math tests reach into the engine's sources for internal headers.
target_include_directories(unit_motion_test_ssd_kernel PRIVATE ${CMAKE_SOURCE_DIR}/client/motion/src)
target_include_directories(unit_motion_test_portable_math PRIVATE ${CMAKE_SOURCE_DIR}/client/motion/src)

# Every unit-test program, so the sanitizer build can make just these (tests/fuzz/build.sh).
add_custom_target(roomcast_unit_tests DEPENDS ${ROOMCAST_UNIT_EXES})

# The motion engine reused from an install (motion_package/run.cmake): find_package() in a
# project of its own, without OpenCV, and the core built from its sources with the scalar
# kernel giving the same vectors. The consumer is built with this tree's flags: a sanitizer
# build's library (ROOMCAST_SANITIZE, ROOMCAST_TSAN, or tests/fuzz/build.sh's CMAKE_CXX_FLAGS)
# needs the sanitizer's runtime there too.
set(ROOMCAST_SANITIZER_FLAGS "${CMAKE_CXX_FLAGS}")
if(ROOMCAST_SANITIZE)
  string(APPEND ROOMCAST_SANITIZER_FLAGS " -fsanitize=address,undefined")
elseif(ROOMCAST_TSAN)
  string(APPEND ROOMCAST_SANITIZER_FLAGS " -fsanitize=thread")
endif()
add_test(NAME motion.package
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${CMAKE_BINARY_DIR} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
                 -DWORK_DIR=${CMAKE_BINARY_DIR}/motion-package -DGENERATOR=${CMAKE_GENERATOR}
                 -DCXX=${CMAKE_CXX_COMPILER} "-DFLAGS=${ROOMCAST_SANITIZER_FLAGS}"
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/motion_package/run.cmake)
set_tests_properties(motion.package PROPERTIES TIMEOUT 600 LABELS unit)

# The motion engine's native and WebAssembly builds compared vector for vector (tests/wasm:
# motion_replay runs a clip through the engine's C interface natively, motion_replay.js the
# page's WASM module under node; about 5 s). Without emscripten the test is not added.
add_executable(motion_replay wasm/motion_replay.cpp)
target_link_libraries(motion_replay PRIVATE roomcast_motion_api CLI11::CLI11 opencv_imgproc opencv_imgcodecs)
if(ROOMCAST_WASM)
  add_test(NAME motion.wasm_equal
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/wasm/compare.sh $<TARGET_FILE:motion_replay>
                   ${ROOMCAST_MOTION_WASM_JS} ${CMAKE_BINARY_DIR}/motion-wasm)
  set_tests_properties(motion.wasm_equal PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS unit)
  # A unit test: what the sanitizer build's unit tests (roomcast_unit_tests) need too.
  add_dependencies(roomcast_unit_tests motion_replay roomcast_motion_wasm)
endif()

# roomcast-eval: accuracy and figure tools, one subcommand per eval/*.cpp.
file(GLOB ROOMCAST_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/eval/*.cpp)
add_executable(roomcast-eval ${ROOMCAST_EVAL_SOURCES})
target_include_directories(roomcast-eval PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/eval)
target_link_libraries(roomcast-eval PRIVATE ${ROOMCAST_ALL_LIBS} CLI11::CLI11 nlohmann_json::nlohmann_json
                                            PkgConfig::LIBAV)
install(TARGETS roomcast-eval RUNTIME DESTINATION bin)

if(ROOMCAST_BUILD_BENCH)
  file(GLOB ROOMCAST_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
  foreach(bench_src IN LISTS ROOMCAST_BENCH_SOURCES)
    get_filename_component(bench ${bench_src} NAME_WE)
    add_executable(${bench} ${bench_src})
    target_link_libraries(${bench} PRIVATE ${ROOMCAST_ALL_LIBS} benchmark::benchmark)
    target_compile_definitions(${bench} PRIVATE ROOMCAST_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  endforeach()
endif()

file(GLOB ROOMCAST_INTEGRATION_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.sh)
# integration/lib.sh is the set-up the tests source, not a test.
list(FILTER ROOMCAST_INTEGRATION_TESTS EXCLUDE REGEX "/lib\\.sh$")
foreach(test_sh IN LISTS ROOMCAST_INTEGRATION_TESTS)
  get_filename_component(test_name ${test_sh} NAME_WE)
  add_test(NAME integration.${test_name} COMMAND bash ${test_sh})
  set_tests_properties(integration.${test_name} PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 600 ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS integration)
endforeach()

# The C++ sources follow .clang-format (tests/style/clang_format.sh).
add_test(NAME style.clang_format COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/style/clang_format.sh)
set_tests_properties(style.clang_format PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300 ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS style)

# The multi-host fault lab (tests/lab/run.sh: network namespaces, needs root, else 77) and a
# short soak (tests/lab/soak.sh, 45 s here; run it for 10 minutes by hand). RUN_SERIAL: the
# lab checks times (1 s, 5 s) that a parallel build or test would distort.
add_test(NAME lab.faults COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lab/run.sh)
set_tests_properties(lab.faults PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 400 RUN_SERIAL TRUE
  ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS lab)
# The editor port under 1100 connections that never authenticate (tests/lab/conn_flood.sh,
# about 50 s; needs root for ss -K, else 77).
add_test(NAME lab.editor_conn_flood COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lab/conn_flood.sh)
set_tests_properties(lab.editor_conn_flood PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 RUN_SERIAL TRUE
  ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS lab)
# 10^4 wrong pairing codes from 16 loopback addresses (tests/lab/pairing_guesses.sh, ~15 s,
# no root): at most pairing_max_failures compared per window, the right code pairs after.
add_test(NAME lab.pairing_guesses COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lab/pairing_guesses.sh)
set_tests_properties(lab.pairing_guesses PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 RUN_SERIAL TRUE
  ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS lab)
add_test(NAME lab.soak COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lab/soak.sh --duration-s 45 --warmup-s 15)
set_tests_properties(lab.soak PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 200 RUN_SERIAL TRUE
  ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS lab)
# The editor's wall clock stepped by -60 s with libfaketime on the editor process only
# (tests/lab/clock_step.sh, about 40 s; 77 without faketime).
add_test(NAME lab.clock_step COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lab/clock_step.sh)
set_tests_properties(lab.clock_step PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE
  ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS lab)

# HTTP slowloris (tests/lab/http_slowloris.sh, root, a namespace of its own, about 45 s): the
# dashboard and viewers keep working while 500 connections trickle header bytes.
add_test(NAME lab.http_slowloris COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lab/http_slowloris.sh)
set_tests_properties(lab.http_slowloris PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 180 RUN_SERIAL TRUE
  ENVIRONMENT "${ROOMCAST_TEST_ENV}" LABELS lab)

# Hostile input: libFuzzer targets under ASan+UBSan, and every unit test again under the
# same sanitizers. They need clang, so the normal build registers a test that makes a
# separate clang build of the whole tree (tests/fuzz/build.sh: the fuzz targets and the unit
# tests; skipped with 77 without clang), one bounded run per target (ROOMCAST_FUZZ_SECONDS,
# default 30 s) and asan.unit (tests/asan/run.sh: the unit tests in that tree, where a leak,
# overflow, use after free or UB aborts the test that caused it). That clang build itself
# (ROOMCAST_FUZZ=ON) only adds the targets.
if(ROOMCAST_FUZZ)
  add_subdirectory(fuzz)
else()
  add_test(NAME fuzz.build COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/build.sh ${CMAKE_BINARY_DIR}/fuzz)
  set_tests_properties(fuzz.build PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 3600
    FIXTURES_SETUP roomcast_fuzz LABELS fuzz ENVIRONMENT "${ROOMCAST_TEST_ENV}")
  include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz/targets.cmake)
  foreach(target IN LISTS ROOMCAST_FUZZ_TARGETS)
    add_test(NAME fuzz.${target}
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run.sh ${CMAKE_BINARY_DIR}/fuzz ${target})
    set_tests_properties(fuzz.${target} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600
      FIXTURES_REQUIRED roomcast_fuzz LABELS fuzz ENVIRONMENT "${ROOMCAST_TEST_ENV}")
  endforeach()
  # Left out there: test_walking's leave clip, whose seed 3 under clang's arithmetic tracks the
  # look-alike for the evidence timeout while he is out (29 frames; gcc's build: 0). A real
  # fragility of the leave rule (docs/notes/tracking.md), not a sanitizer finding: it runs in
  # the normal build.
  add_test(NAME asan.unit COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/asan/run.sh ${CMAKE_BINARY_DIR}/fuzz
                                  -E test_walking)
  # RUN_SERIAL: the unit tests under ASan run 2-3x slower, and beside the fuzzers (a core
  # each) their timing checks (reconnections, IMU spacing) failed now and then in CI.
  set_tests_properties(asan.unit PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 1800 RUN_SERIAL TRUE
    FIXTURES_REQUIRED roomcast_fuzz LABELS "asan;fuzz")
endif()
