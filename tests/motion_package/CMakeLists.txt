# A program that reuses the motion engine from an install (tests/motion_package/run.cmake):
# it knows roomcast only through find_package(roomcast_motion), and OpenCV not at all.
# With ROOMCAST_MOTION_SOURCE_DIR it also builds the engine's core from its sources with the
# scalar kernel (ROOMCAST_MOTION_NO_SIMD): the core compiles alone, with no OpenCV include
# path, and gives the installed (SIMD) build's answers.
cmake_minimum_required(VERSION 3.25)
project(roomcast_motion_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(roomcast_motion 0.1 REQUIRED)
add_executable(motion_consumer consumer.cpp)
target_link_libraries(motion_consumer PRIVATE roomcast::motion)

if(ROOMCAST_MOTION_SOURCE_DIR)
  file(GLOB core_sources ${ROOMCAST_MOTION_SOURCE_DIR}/src/*.cpp)
  add_library(motion_core_scalar STATIC ${core_sources})
  target_include_directories(motion_core_scalar PUBLIC ${ROOMCAST_MOTION_SOURCE_DIR}/include)
  target_compile_definitions(motion_core_scalar PRIVATE ROOMCAST_MOTION_NO_SIMD)
  add_executable(motion_consumer_scalar consumer.cpp)
  target_link_libraries(motion_consumer_scalar PRIVATE motion_core_scalar)
endif()
