# roomcast_output: the programme in H.264 (libavcodec/libx264) and its publishing to streaming
# servers (libavformat: RTMP, RTSP, SRT) and MP4 files. Depends on roomcast_common, OpenCV and
# FFmpeg's libraries (Debian's libavcodec-dev, libavformat-dev, libavutil-dev); nothing else
# under server/. The editor app creates it when something consumes the encode.
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET GLOBAL libavcodec libavformat libavutil)
file(GLOB ROOMCAST_OUTPUT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(roomcast_output STATIC ${ROOMCAST_OUTPUT_SOURCES})
target_include_directories(roomcast_output PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(roomcast_output PUBLIC roomcast_common ${OpenCV_LIBS} Threads::Threads
                                      PRIVATE PkgConfig::LIBAV spdlog::spdlog)
set_target_properties(roomcast_output PROPERTIES POSITION_INDEPENDENT_CODE ON)
