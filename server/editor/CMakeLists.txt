# server/editor: the virtual editor.
#   roomcast_editor      ingest, director, epipolar coordinator, programme, sessions (library)
#   http/                roomcast_http: dashboard, MJPEG streams, API, metrics
#   recording/           roomcast_recording: the programme's recording in segments
#   output/              roomcast_output: the programme in H.264, published to streaming servers
#   input/               roomcast_input: the mouse service and pointer injectors
#   app/                 roomcast_editor_app + the roomcast-editor program: wires them together
add_subdirectory(http)
add_subdirectory(recording)
add_subdirectory(output)
add_subdirectory(input)

file(GLOB ROOMCAST_EDITOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(roomcast_editor STATIC ${ROOMCAST_EDITOR_SOURCES})
target_include_directories(roomcast_editor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Handhelds drive the mouse service; the core knows nothing of HTTP (the app wires it).
# The head-pose service (its own thread) runs the pure headpose library.
find_package(Threads REQUIRED)
target_link_libraries(roomcast_editor PUBLIC roomcast_common roomcast_input roomcast_headpose
                      nlohmann_json::nlohmann_json Threads::Threads)
set_target_properties(roomcast_editor PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_subdirectory(app)
