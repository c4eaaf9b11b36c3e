# The manual against the server: every grpcurl line in docs/*.md and README.md
# must name a method reflection resolves, with a -d body its request type
# accepts. Debian 12 packages no grpcurl, so the test asks reflection v1 the
# way grpcurl does, through the C++ client (tests/server/rpc/reflection_client.h).
if(NOT TARGET valet_rpc_test_support)
  return()
endif()
valet_add_test(NAME docs_grpcurl_test LABEL integration TIMEOUT 300
  SOURCES grpcurl_commands.cc grpcurl_docs_test.cc
  LIBS valet_rpc_test_support valet_grpc_std_protos)
add_dependencies(docs_grpcurl_test valet-server)
