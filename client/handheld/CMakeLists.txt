# roomcast_handheld: frame sources (file, V4L2 via OpenCV, synthetic plane), button input, the
# link to the editor (common's FramedConnection) and the capture -> motion -> send loop;
# roomcast-handheld is its command line. Depends on roomcast_motion (through its OpenCV
# adapter), roomcast_imu and roomcast_common (framing, proto, log, backoff), never on server/.
file(GLOB ROOMCAST_HANDHELD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(roomcast_handheld STATIC ${ROOMCAST_HANDHELD_SOURCES})
target_include_directories(roomcast_handheld PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_handheld
  PUBLIC roomcast_motion roomcast_imu roomcast_common Boost::headers Threads::Threads
  PRIVATE roomcast_motion_opencv nlohmann_json::nlohmann_json)
set_target_properties(roomcast_handheld PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(roomcast-handheld ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(roomcast-handheld PRIVATE roomcast_handheld CLI11::CLI11)
install(TARGETS roomcast-handheld RUNTIME DESTINATION bin)
