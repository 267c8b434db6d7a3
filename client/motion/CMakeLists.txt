# roomcast_motion: block-matching motion engine, feature selection and rotation tracking of
# the handheld. Pure computation on plain grey images (GreyImage): standard C++ only, no
# OpenCV and no x86-only code (src/ssd_kernel.hpp: SSE2, WebAssembly SIMD, NEON or scalar),
# so the same sources build natively and for the phone page. Installed (component
# motion-dev) with its headers and an exported CMake package: find_package(roomcast_motion),
# then link roomcast::motion.
add_library(roomcast_motion STATIC
  src/block_matcher.cpp
  src/feature_selector.cpp
  src/motion_engine.cpp
  src/rotation_quantiser.cpp)
add_library(roomcast::motion ALIAS roomcast_motion)
target_include_directories(roomcast_motion PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(roomcast_motion PUBLIC cxx_std_20)
set_target_properties(roomcast_motion PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME motion)
# No fused multiply-add: the native and WebAssembly builds round every operation alike and
# give the same vectors bit for bit (tests/wasm).
set(ROOMCAST_MOTION_FP_FLAGS -ffp-contract=off)
target_compile_options(roomcast_motion PRIVATE ${ROOMCAST_MOTION_FP_FLAGS})

# The engine behind a C interface (wasm/motion_api.h): what the phone page's WebAssembly
# exports, built natively too for the test that compares the two builds (tests/wasm).
add_library(roomcast_motion_api STATIC wasm/motion_api.cpp)
target_include_directories(roomcast_motion_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/wasm)
target_link_libraries(roomcast_motion_api PUBLIC roomcast_motion)
target_compile_options(roomcast_motion_api PRIVATE ${ROOMCAST_MOTION_FP_FLAGS})

# The same sources compiled to WebAssembly with emscripten (Debian's package), when emcc is
# found: ${CMAKE_BINARY_DIR}/web/roomcast_motion.js (the loader, a factory RoomcastMotion()
# that the page's Web Worker and node call) and roomcast_motion.wasm, built with WASM SIMD
# (-msimd128: ssd_kernel.hpp's wasm path, as SSE2 natively). ROOMCAST_WASM=OFF skips it.
find_program(ROOMCAST_EMCC emcc)
if(ROOMCAST_EMCC)
  option(ROOMCAST_WASM "Build the motion engine to WebAssembly for the phone page" ON)
else()
  option(ROOMCAST_WASM "Build the motion engine to WebAssembly for the phone page" OFF)
endif()
if(ROOMCAST_WASM)
  if(NOT ROOMCAST_EMCC)
    message(FATAL_ERROR "ROOMCAST_WASM=ON but emcc was not found (apt-get install emscripten)")
  endif()
  set(ROOMCAST_MOTION_WASM_DIR ${CMAKE_BINARY_DIR}/web CACHE INTERNAL "")
  set(ROOMCAST_MOTION_WASM_JS ${ROOMCAST_MOTION_WASM_DIR}/roomcast_motion.js CACHE INTERNAL "")
  set(ROOMCAST_MOTION_WASM ${ROOMCAST_MOTION_WASM_DIR}/roomcast_motion.wasm CACHE INTERNAL "")
  file(GLOB motion_core_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
  file(GLOB motion_core_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.hpp
       ${CMAKE_CURRENT_SOURCE_DIR}/include/roomcast/motion/*.hpp)
  set(motion_exports _rc_motion_create _rc_motion_destroy _rc_motion_frame _rc_motion_step_grey
      _rc_motion_step_rgba _rc_motion_result _rc_motion_reset _rc_motion_simd)
  list(JOIN motion_exports "," motion_exports)
  # emcc runs its JavaScript tools under node, which finds Debian's node modules there.
  add_custom_command(
    OUTPUT ${ROOMCAST_MOTION_WASM_JS} ${ROOMCAST_MOTION_WASM}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ROOMCAST_MOTION_WASM_DIR}
    COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=/usr/share/nodejs
            ${ROOMCAST_EMCC} -O2 -msimd128 ${ROOMCAST_MOTION_FP_FLAGS} -std=c++20
            -I${CMAKE_CURRENT_SOURCE_DIR}/include ${motion_core_sources}
            ${CMAKE_CURRENT_SOURCE_DIR}/wasm/motion_api.cpp -o ${ROOMCAST_MOTION_WASM_JS}
            -sMODULARIZE=1 -sEXPORT_NAME=RoomcastMotion -sALLOW_MEMORY_GROWTH=1
            -sENVIRONMENT=web,worker,node -sEXPORTED_FUNCTIONS=${motion_exports}
            -sEXPORTED_RUNTIME_METHODS=UTF8ToString
    DEPENDS ${motion_core_sources} ${motion_core_headers} ${CMAKE_CURRENT_SOURCE_DIR}/wasm/motion_api.cpp
            ${CMAKE_CURRENT_SOURCE_DIR}/wasm/motion_api.h
    COMMENT "Compiling the motion engine to WebAssembly (emcc)"
    VERBATIM)
  add_custom_target(roomcast_motion_wasm ALL DEPENDS ${ROOMCAST_MOTION_WASM_JS} ${ROOMCAST_MOTION_WASM})
endif()

# roomcast_motion_opencv: the native programs' adapters (cv::Mat -> GreyImage, geometry),
# header-only; the only part of the engine that knows OpenCV.
add_library(roomcast_motion_opencv INTERFACE)
target_include_directories(roomcast_motion_opencv INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/opencv/include)
target_include_directories(roomcast_motion_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(roomcast_motion_opencv INTERFACE roomcast_motion opencv_core)

# Development files: a component of their own, left out of a plain install and so of the
# Debian package (which ships the programs). For a program that reuses the engine:
#   cmake --install build/release --component motion-dev --prefix /opt/roomcast
# (tests/motion_package: a consumer project built against such an install).
include(CMakePackageConfigHelpers)
set(ROOMCAST_MOTION_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/roomcast_motion)
install(TARGETS roomcast_motion EXPORT roomcast_motionTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT motion-dev EXCLUDE_FROM_ALL
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT motion-dev
        EXCLUDE_FROM_ALL)
install(EXPORT roomcast_motionTargets NAMESPACE roomcast:: DESTINATION ${ROOMCAST_MOTION_CMAKE_DIR}
        COMPONENT motion-dev EXCLUDE_FROM_ALL)
configure_package_config_file(cmake/roomcast_motionConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/roomcast_motionConfig.cmake INSTALL_DESTINATION ${ROOMCAST_MOTION_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/roomcast_motionConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/roomcast_motionConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/roomcast_motionConfigVersion.cmake
        DESTINATION ${ROOMCAST_MOTION_CMAKE_DIR} COMPONENT motion-dev EXCLUDE_FROM_ALL)
