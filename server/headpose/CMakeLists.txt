# roomcast_headpose: 3-D head pose from calibrated cameras (seeds/human-friendly-robot-systems
# §4): facial model, acquisition, feature tracking with normalized correlation, stereo
# matching, reliability-weighted rigid fit, error recovery. Pure computation (no sockets,
# no threads, no files); depends on roomcast_common and OpenCV only.
add_library(roomcast_headpose STATIC
  src/rigid_fit.cpp
  src/facial_model.cpp
  src/acquisition.cpp
  src/head_tracker.cpp
  src/face_texture.cpp)
target_include_directories(roomcast_headpose PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_headpose PUBLIC roomcast_common ${OpenCV_LIBS} PRIVATE Eigen3::Eigen)
set_target_properties(roomcast_headpose PROPERTIES POSITION_INDEPENDENT_CODE ON)
