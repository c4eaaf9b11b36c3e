# valet_transport: how Valet's clients (valet-car, valetctl, tests) reach
# valet-server: channel credentials built from PEM files (TLS, a client
# certificate for mTLS) and the operator's bearer token. The server does not
# link it: its side lives in server/rpc/access_policy.
add_library(valet_transport STATIC client_channel.cc operator_token.cc)
target_include_directories(valet_transport PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_transport PUBLIC valet_common gRPC::grpc++)
valet_target_defaults(valet_transport)
