cmake_minimum_required(VERSION 3.25)
project(roomcast VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(ROOMCAST_WERROR "Treat warnings as errors" OFF)
option(ROOMCAST_SANITIZE "Build with ASan+UBSan" OFF)
option(ROOMCAST_BUILD_BENCH "Build Google Benchmark targets" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

add_compile_options(-Wall -Wextra)
if(ROOMCAST_WERROR)
  add_compile_options(-Werror)
endif()
if(ROOMCAST_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Every dependency is a Debian 12 package (deploy/packages.txt).
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d objdetect video tracking)
find_package(Boost 1.74 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(X11)
find_package(GTest REQUIRED)
if(ROOMCAST_BUILD_BENCH)
  find_package(benchmark REQUIRED)
endif()

enable_testing()

# Folders and their one-way dependencies: programs -> libraries -> common -> proto.
# A folder is added when it exists, so the tree builds while subsystems land.
add_subdirectory(proto)
add_subdirectory(common)
# server/editor adds its http/ and input/ subfolders itself.
foreach(dir IN ITEMS server/tracking server/headpose server/worker server/editor
                     client/motion client/handheld tests)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

include(GNUInstallDirs)
install(FILES README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
include(deploy/packaging.cmake)
