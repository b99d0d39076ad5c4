# The public API (proto/ngf/v1/ngf.proto), compiled to C++ messages and the gRPC service.
set(NGF_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/ngf/v1/ngf.proto)
set(NGF_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(NGF_PROTO_SRCS ${NGF_PROTO_OUT}/ngf/v1/ngf.pb.cc ${NGF_PROTO_OUT}/ngf/v1/ngf.grpc.pb.cc)
set(NGF_PROTO_HDRS ${NGF_PROTO_OUT}/ngf/v1/ngf.pb.h ${NGF_PROTO_OUT}/ngf/v1/ngf.grpc.pb.h)
if(TARGET gRPC::grpc_cpp_plugin)
  set(NGF_GRPC_PLUGIN $<TARGET_FILE:gRPC::grpc_cpp_plugin>)
else()
  find_program(NGF_GRPC_PLUGIN grpc_cpp_plugin REQUIRED)
endif()
file(MAKE_DIRECTORY ${NGF_PROTO_OUT})
add_custom_command(
  OUTPUT ${NGF_PROTO_SRCS} ${NGF_PROTO_HDRS}
  COMMAND protobuf::protoc ARGS --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${NGF_PROTO_OUT}
          --grpc_out=${NGF_PROTO_OUT} --plugin=protoc-gen-grpc=${NGF_GRPC_PLUGIN} ${NGF_PROTO}
  DEPENDS ${NGF_PROTO}
  COMMENT "protoc ngf/v1/ngf.proto")
add_library(ngf_proto STATIC ${NGF_PROTO_SRCS})
# Generated code: not ours to keep warning-free.
target_compile_options(ngf_proto PRIVATE -w)
target_include_directories(ngf_proto SYSTEM PUBLIC ${NGF_PROTO_OUT})
target_link_libraries(ngf_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# Messages ↔ engine types, with the checks of every request field (server and clients).
add_library(ngf_proto_convert STATIC ${CMAKE_CURRENT_SOURCE_DIR}/convert/src/proto_convert.cc)
target_include_directories(ngf_proto_convert PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/convert/include)
target_link_libraries(ngf_proto_convert PUBLIC ngf_proto ngf_core ngf_io ngf_grasp
                      PRIVATE ngf::opencv)
