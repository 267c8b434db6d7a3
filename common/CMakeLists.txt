# roomcast_common: wire framing, config, geometry & calibration, image codec helpers,
# logging and the synthetic classroom. Depends on proto and third-party libraries only.
# src/scene/: the synthetic classroom's parts, with internal headers (included as "scene/...").
file(GLOB ROOMCAST_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/scene/*.cpp)
add_library(roomcast_common STATIC ${ROOMCAST_COMMON_SOURCES})
target_include_directories(roomcast_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(roomcast_common
  PUBLIC roomcast_proto ${OpenCV_LIBS} yaml-cpp spdlog::spdlog Boost::headers Threads::Threads
         OpenSSL::SSL OpenSSL::Crypto
  PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
set_target_properties(roomcast_common PROPERTIES POSITION_INDEPENDENT_CODE ON)
# The internal headers (src/, e.g. scene/primitive.hpp) for common's own unit tests only.
add_library(roomcast_common_internal INTERFACE)
target_include_directories(roomcast_common_internal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)

# Programs that belong to common's job (one .cpp each under tools/).
file(GLOB ROOMCAST_COMMON_TOOLS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/*.cpp)
foreach(tool_src IN LISTS ROOMCAST_COMMON_TOOLS)
  get_filename_component(tool ${tool_src} NAME_WE)
  string(REPLACE "_" "-" tool_name "roomcast-${tool}")
  add_executable(${tool_name} ${tool_src})
  target_link_libraries(${tool_name} PRIVATE roomcast_common CLI11::CLI11 PkgConfig::TOMLPP)
  install(TARGETS ${tool_name} RUNTIME DESTINATION bin)
endforeach()
