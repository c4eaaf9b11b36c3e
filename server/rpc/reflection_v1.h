// grpc.reflection.v1.ServerReflection, which newer clients (grpcurl 1.8.8
// and later) ask before v1alpha. Debian's libgrpc++_reflection (gRPC 1.51)
// serves only v1alpha; v1 is the same messages in a new package, so this
// answers it from the same place: the process's generated descriptor pool,
// listing the services the server actually registered.
#ifndef VALET_SERVER_RPC_REFLECTION_V1_H_
#define VALET_SERVER_RPC_REFLECTION_V1_H_

#include <grpcpp/impl/server_builder_option.h>

#include <memory>
#include <string>
#include <vector>

#include "common/status.h"
#include "grpc/reflection/v1/reflection.grpc.pb.h"

namespace valet::rpc {

class ReflectionV1Service final : public grpc::reflection::v1::ServerReflection::Service {
 public:
  grpc::Status ServerReflectionInfo(
      grpc::ServerContext* context,
      grpc::ServerReaderWriter<grpc::reflection::v1::ServerReflectionResponse,
                               grpc::reflection::v1::ServerReflectionRequest>* stream) override;

  // Every service the server registered, v1alpha reflection and the default
  // health service included; empty until the server has started.
  std::vector<std::string> services() const;

  // Called by the builder option once the server has started; `services`
  // is the server's own list and lives as long as the server.
  void SetServiceList(const std::vector<std::string>* services) { services_ = services; }

 private:
  const std::vector<std::string>* services_ = nullptr;
};

// Registers `service` on the server being built and hands it the server's
// service list: ServerBuilder::SetOption(MakeReflectionV1Option(service)).
std::unique_ptr<grpc::ServerBuilderOption> MakeReflectionV1Option(
    std::shared_ptr<ReflectionV1Service> service);

// INTERNAL naming the first service whose descriptor the generated pool
// lacks: reflection would list it and then fail to describe it (what
// grpcurl met with the health service before its descriptors were linked).
Status CheckServicesResolvable(const std::vector<std::string>& services);

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_REFLECTION_V1_H_
