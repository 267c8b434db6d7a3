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

# The phone page (handheld/: HTML and scripts) and, when emscripten built it, the motion
# engine's WebAssembly (client/motion: build/web/roomcast_motion.{js,wasm}), compiled in the
# same way; src/handheld_page.cpp serves them by name.
set(ROOMCAST_HANDHELD_FILES index.html handheld.js engine_worker.js envelope.js)
set(ROOMCAST_HANDHELD_CPP)
foreach(name IN LISTS ROOMCAST_HANDHELD_FILES)
  string(MAKE_C_IDENTIFIER ${name} id)
  set(out ${CMAKE_CURRENT_BINARY_DIR}/handheld_${id}.cpp)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${CMAKE_CURRENT_SOURCE_DIR}/handheld/${name} -DOUTPUT=${out}
            -DNAMESPACE=roomcast::http::handheld -DNAME=${id}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/handheld/${name} ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
    COMMENT "Embedding the phone page's ${name}")
  list(APPEND ROOMCAST_HANDHELD_CPP ${out})
endforeach()
if(ROOMCAST_WASM)
  foreach(input IN ITEMS ${ROOMCAST_MOTION_WASM_JS} ${ROOMCAST_MOTION_WASM})
    get_filename_component(name ${input} NAME)
    string(MAKE_C_IDENTIFIER ${name} id)
    set(out ${CMAKE_CURRENT_BINARY_DIR}/handheld_${id}.cpp)
    add_custom_command(
      OUTPUT ${out}
      COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${out} -DNAMESPACE=roomcast::http::handheld
              -DNAME=${id} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
      DEPENDS ${input} roomcast_motion_wasm ${CMAKE_CURRENT_SOURCE_DIR}/embed_file.cmake
      COMMENT "Embedding the motion engine's ${name}")
    list(APPEND ROOMCAST_HANDHELD_CPP ${out})
  endforeach()
endif()

add_library(roomcast_http STATIC ${ROOMCAST_HTTP_SOURCES} ${ROOMCAST_DASHBOARD_CPP}
                                 ${ROOMCAST_HANDHELD_CPP})
if(ROOMCAST_WASM)
  target_compile_definitions(roomcast_http PRIVATE ROOMCAST_HTTP_WASM=1)
endif()
target_include_directories(roomcast_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(roomcast_http PUBLIC roomcast_common Boost::headers nlohmann_json::nlohmann_json
                                           Threads::Threads
                                    PRIVATE ${OpenCV_LIBS} PkgConfig::QRENCODE)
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
