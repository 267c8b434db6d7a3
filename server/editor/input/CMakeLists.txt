# roomcast_input: the editor's mouse service (pointer filter with the safety envelope,
# session arbitration, heartbeat watchdog) and the pointer injectors (uinput, XTest, none).
# Depends on roomcast_common (config, proto, logging) and, when found, libX11 + libXtst.
# Added by server/editor/CMakeLists.txt (add_subdirectory(input)).
set(ROOMCAST_INPUT_SOURCES
  src/latency_recorder.cpp
  src/make_injector.cpp
  src/mouse_service.cpp
  src/pointer_filter.cpp
  src/rate_bucket.cpp
  src/uinput_injector.cpp)
if(TARGET X11::X11 AND TARGET X11::Xtst)
  list(APPEND ROOMCAST_INPUT_SOURCES src/xtest_injector.cpp)
endif()

add_library(roomcast_input STATIC ${ROOMCAST_INPUT_SOURCES})
target_include_directories(roomcast_input PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_input PUBLIC roomcast_common nlohmann_json::nlohmann_json)
if(TARGET X11::X11 AND TARGET X11::Xtst)
  target_link_libraries(roomcast_input PRIVATE X11::Xtst X11::X11)
  target_compile_definitions(roomcast_input PUBLIC ROOMCAST_HAVE_XTEST=1)
else()
  message(STATUS "roomcast_input: libX11/libXtst not found, building without the XTest injector")
endif()
set_target_properties(roomcast_input PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Programs (one .cpp each under tools/): roomcast-mouse-check, a test tool
# (tests/integration/mouse_xvfb.sh): built, not installed.
file(GLOB ROOMCAST_INPUT_TOOLS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cpp)
foreach(tool_src IN LISTS ROOMCAST_INPUT_TOOLS)
  get_filename_component(tool ${tool_src} NAME_WE)
  string(REPLACE "_" "-" tool_name "roomcast-${tool}")
  add_executable(${tool_name} ${tool_src})
  target_link_libraries(${tool_name} PRIVATE roomcast_input CLI11::CLI11)
  if(TARGET X11::X11)
    target_link_libraries(${tool_name} PRIVATE X11::X11)
  endif()
endforeach()
