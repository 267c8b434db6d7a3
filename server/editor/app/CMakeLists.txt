# roomcast_editor_app: the editor core wired to the HTTP output and the mouse service, and
# the roomcast-editor program. Needs roomcast_http and roomcast_tracking (model files).
file(GLOB ROOMCAST_EDITOR_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(roomcast_editor_app STATIC ${ROOMCAST_EDITOR_APP_SOURCES})
target_include_directories(roomcast_editor_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_editor_app PUBLIC roomcast_editor roomcast_http roomcast_recording
                                                 roomcast_output roomcast_input
                                          PRIVATE roomcast_tracking)

add_executable(roomcast-editor roomcast_editor.cpp)
target_link_libraries(roomcast-editor PRIVATE roomcast_editor_app CLI11::CLI11)
install(TARGETS roomcast-editor RUNTIME DESTINATION bin)
