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
