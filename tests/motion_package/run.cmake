# The motion engine as another project reuses it. Installs the motion-dev component of the
# build tree BUILD_DIR into WORK_DIR/stage, configures and builds tests/motion_package
# against that install (find_package(roomcast_motion), no OpenCV), runs the consumer, and
# runs the same consumer on the core built from its sources with the scalar kernel: both must
# find every vector and print the same lines.
#   cmake -DBUILD_DIR=... -DSOURCE_DIR=... -DWORK_DIR=... -DGENERATOR=... -DCXX=...
#         [-DFLAGS=<compile and link flags, e.g. a sanitizer's>] -P run.cmake
foreach(var BUILD_DIR SOURCE_DIR WORK_DIR GENERATOR CXX)
  if(NOT DEFINED ${var})
    message(FATAL_ERROR "run.cmake: -D${var}=... missing")
  endif()
endforeach()

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(run_output "${out}" PARENT_SCOPE)
endfunction()

file(REMOVE_RECURSE ${WORK_DIR})
set(stage ${WORK_DIR}/stage)
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --component motion-dev --prefix ${stage})
file(GLOB_RECURSE config ${stage}/*/cmake/roomcast_motion/roomcast_motionConfig.cmake)
if(NOT EXISTS ${stage}/include/roomcast/motion/motion_engine.hpp OR NOT config)
  message(FATAL_ERROR "the headers or the package config were not installed in ${stage}")
endif()
file(GLOB_RECURSE opencv_headers ${stage}/include/*opencv*)
if(opencv_headers)
  message(FATAL_ERROR "the OpenCV adapter was installed with the core: ${opencv_headers}")
endif()

run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/motion_package -B ${WORK_DIR}/build -G ${GENERATOR}
    -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${stage}
    "-DCMAKE_CXX_FLAGS=${FLAGS}" "-DCMAKE_EXE_LINKER_FLAGS=${FLAGS}"
    -DROOMCAST_MOTION_SOURCE_DIR=${SOURCE_DIR}/client/motion)
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/motion_consumer)
set(installed "${run_output}")
run(${WORK_DIR}/build/motion_consumer_scalar)
if(NOT installed STREQUAL run_output)
  message(FATAL_ERROR "the scalar core differs from the installed one:\n${installed}\n---\n${run_output}")
endif()
message(STATUS "installed package and scalar core agree:\n${installed}")
