# roomcast_recording: the programme's recording (segmented MJPEG AVI files written from a
# FrameHub stream, without re-encoding). Depends on roomcast_http (FrameHub, the metrics text)
# and roomcast_common; nothing else under server/.
add_library(roomcast_recording STATIC src/recorder.cpp src/avi_mjpeg_writer.cpp)
target_include_directories(roomcast_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_recording PUBLIC roomcast_http roomcast_common)
set_target_properties(roomcast_recording PROPERTIES POSITION_INDEPENDENT_CODE ON)
