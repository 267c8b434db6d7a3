# server/editor: the virtual editor.
#   roomcast_editor      ingest, director, epipolar coordinator, programme, sessions (library)
#   http/                roomcast_http: dashboard, MJPEG streams, API, metrics, recorder
#   input/               roomcast_input: the mouse service and pointer injectors
#   app/                 roomcast_editor_app + the roomcast-editor program: wires them together
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/http/CMakeLists.txt")
  add_subdirectory(http)
endif()
if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/input/CMakeLists.txt" AND NOT TARGET roomcast_input)
  add_subdirectory(input)
endif()

file(GLOB ROOMCAST_EDITOR_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(roomcast_editor STATIC ${ROOMCAST_EDITOR_SOURCES})
target_include_directories(roomcast_editor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_editor PUBLIC roomcast_common)
# The editor uses the tracking library for target-model files and their wire form only.
if(TARGET roomcast_tracking)
  target_link_libraries(roomcast_editor PUBLIC roomcast_tracking)
  target_compile_definitions(roomcast_editor PUBLIC ROOMCAST_HAVE_TRACKING=1)
endif()
if(TARGET roomcast_input)
  target_link_libraries(roomcast_editor PUBLIC roomcast_input)
  target_compile_definitions(roomcast_editor PUBLIC ROOMCAST_HAVE_INPUT=1)
endif()
set_target_properties(roomcast_editor PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/app/CMakeLists.txt")
  add_subdirectory(app)
endif()
