# roomcast_worker: capture sources (V4L2, file, synthetic), the frame pipeline, the uplink
# to the editor and clock sync. Depends on roomcast_tracking and roomcast_common; never on
# the editor (they meet on the wire).
file(GLOB ROOMCAST_WORKER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(roomcast_worker STATIC ${ROOMCAST_WORKER_SOURCES})
target_include_directories(roomcast_worker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(roomcast_worker PUBLIC roomcast_tracking roomcast_common Threads::Threads
                                      PRIVATE nlohmann_json::nlohmann_json)
set_target_properties(roomcast_worker PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_executable(roomcast-worker app/main.cpp)
target_link_libraries(roomcast-worker PRIVATE roomcast_worker CLI11::CLI11)
install(TARGETS roomcast-worker RUNTIME DESTINATION bin)
