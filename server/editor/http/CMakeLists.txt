# roomcast_http: the editor's HTTP output (dashboard, MJPEG streams, /api/state, /metrics)
# and the frame hub that feeds it. Depends on roomcast_common, Boost.Beast/Asio (header-only)
# and OpenCV; nothing else under server/.
file(GLOB ROOMCAST_HTTP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# The dashboard page is compiled into the library (no file to install, nothing loaded).
set(ROOMCAST_DASHBOARD_CPP ${CMAKE_CURRENT_BINARY_DIR}/dashboard_html.cpp)
add_custom_command(
  OUTPUT ${ROOMCAST_DASHBOARD_CPP}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/src/dashboard.html
          -DOUTPUT=${ROOMCAST_DASHBOARD_CPP} -DNAMESPACE=roomcast::http -DNAME=dashboardHtml
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/dashboard.html
          ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
  COMMENT "Embedding the dashboard page")

add_library(roomcast_http STATIC ${ROOMCAST_HTTP_SOURCES} ${ROOMCAST_DASHBOARD_CPP})
target_include_directories(roomcast_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(roomcast_http PUBLIC roomcast_common Boost::headers nlohmann_json::nlohmann_json
                                           Threads::Threads
                                    PRIVATE ${OpenCV_LIBS})
set_target_properties(roomcast_http PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Programs of this folder (one .cpp each under tools/): roomcast-http-demo, roomcast-http-load.
# Test and measurement tools (tests/integration/http_*.sh): built, not installed.
file(GLOB ROOMCAST_HTTP_TOOLS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cpp)
foreach(tool_src IN LISTS ROOMCAST_HTTP_TOOLS)
  get_filename_component(tool ${tool_src} NAME_WE)
  string(REPLACE "_" "-" tool_name "roomcast-${tool}")
  add_executable(${tool_name} ${tool_src})
  target_link_libraries(${tool_name} PRIVATE roomcast_http roomcast_recording CLI11::CLI11 ${OpenCV_LIBS})
endforeach()
