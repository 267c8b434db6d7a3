# roomcast_imu: the handheld's inertial input (IIO sysfs and CSV replay sources, axis map,
# gravity filter, roll from gravity). Client side, standard C++ only (no OpenCV), so the
# phone page's WebAssembly build can take the same sources as the motion engine.
add_library(roomcast_imu STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/imu.cpp)
target_include_directories(roomcast_imu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(roomcast_imu PROPERTIES POSITION_INDEPENDENT_CODE ON)
