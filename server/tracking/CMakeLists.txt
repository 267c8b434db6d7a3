# roomcast_tracking: the colour particle-filter tracker, histograms and target models.
# Pure computation (no sockets, no threads); depends on roomcast_common and OpenCV only.
add_library(roomcast_tracking STATIC
  src/color_histogram.cpp
  src/target_model.cpp
  src/tracker.cpp
  src/particle_filter.cpp
  src/search_proposal.cpp
  src/background_model.cpp
  src/template_cue.cpp
  src/correlation_filter.cpp
  src/correlation_lock.cpp
  src/histogram_tile_cache.cpp
  src/sample_clusterer.cpp
  src/reinit_hint.cpp
  src/geometry_prior.cpp
  src/motion_evidence.cpp
  src/person_detector.cpp
  src/model_io.cpp
  src/model_file.cpp
  src/auto_enrolment.cpp
  src/person_finder.cpp)
target_include_directories(roomcast_tracking PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_tracking PUBLIC roomcast_common ${OpenCV_LIBS})
set_target_properties(roomcast_tracking PROPERTIES POSITION_INDEPENDENT_CODE ON)

# roomcast-enroll: writes a target-model file from frames and ellipses or ground truth.
add_executable(roomcast-enroll tools/enroll.cpp)
target_link_libraries(roomcast-enroll PRIVATE roomcast_tracking CLI11::CLI11 nlohmann_json::nlohmann_json)
install(TARGETS roomcast-enroll RUNTIME DESTINATION bin)
