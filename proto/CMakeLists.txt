# roomcast_proto: the generated C++ of roomcast.proto. Depends on protobuf only.
set(ROOMCAST_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${ROOMCAST_PROTO_OUT}/roomcast/proto)
add_custom_command(
  OUTPUT ${ROOMCAST_PROTO_OUT}/roomcast/proto/roomcast.pb.cc ${ROOMCAST_PROTO_OUT}/roomcast/proto/roomcast.pb.h
  COMMAND protobuf::protoc --cpp_out=${ROOMCAST_PROTO_OUT}/roomcast/proto -I ${CMAKE_CURRENT_SOURCE_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/roomcast.proto
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/roomcast.proto
  COMMENT "protoc roomcast.proto")
add_library(roomcast_proto STATIC ${ROOMCAST_PROTO_OUT}/roomcast/proto/roomcast.pb.cc)
target_include_directories(roomcast_proto SYSTEM PUBLIC ${ROOMCAST_PROTO_OUT})
target_link_libraries(roomcast_proto PUBLIC protobuf::libprotobuf)
set_target_properties(roomcast_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(roomcast_proto PRIVATE -w)
