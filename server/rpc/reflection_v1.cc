#include "server/rpc/reflection_v1.h"

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <grpcpp/impl/server_builder_plugin.h>
#include <grpcpp/impl/server_initializer.h>

#include <set>

namespace valet::rpc {
namespace {

namespace pb = google::protobuf;
namespace refl = grpc::reflection::v1;

const pb::DescriptorPool& Pool() { return *pb::DescriptorPool::generated_pool(); }

// A file and everything it imports, each once per response: the client
// builds its own pool from them and needs the imports first-hand.
void AddFileWithImports(const pb::FileDescriptor& file, std::set<std::string>& sent,
                        refl::FileDescriptorResponse& out) {
  if (!sent.insert(file.name()).second) return;
  pb::FileDescriptorProto proto;
  file.CopyTo(&proto);
  out.add_file_descriptor_proto(proto.SerializeAsString());
  for (int i = 0; i < file.dependency_count(); ++i) {
    AddFileWithImports(*file.dependency(i), sent, out);
  }
}

grpc::Status Files(const pb::FileDescriptor* file, refl::ServerReflectionResponse& response) {
  std::set<std::string> sent;
  AddFileWithImports(*file, sent, *response.mutable_file_descriptor_response());
  return grpc::Status::OK;
}

grpc::Status NotFound(const std::string& what) {
  return {grpc::StatusCode::NOT_FOUND,
          what + " (list_services names what this server serves)"};
}

grpc::Status Answer(const refl::ServerReflectionRequest& request,
                    const std::vector<std::string>& services,
                    refl::ServerReflectionResponse& response) {
  using Case = refl::ServerReflectionRequest::MessageRequestCase;
  switch (request.message_request_case()) {
    case Case::kListServices:
      for (const std::string& name : services) {
        response.mutable_list_services_response()->add_service()->set_name(name);
      }
      return grpc::Status::OK;
    case Case::kFileByFilename: {
      const pb::FileDescriptor* file = Pool().FindFileByName(request.file_by_filename());
      if (file == nullptr) {
        return NotFound("no file \"" + request.file_by_filename() + "\" in this server");
      }
      return Files(file, response);
    }
    case Case::kFileContainingSymbol: {
      const pb::FileDescriptor* file =
          Pool().FindFileContainingSymbol(request.file_containing_symbol());
      if (file == nullptr) {
        return NotFound("no symbol \"" + request.file_containing_symbol() +
                        "\" in this server: give a fully qualified service, method, message "
                        "or enum name");
      }
      return Files(file, response);
    }
    case Case::kFileContainingExtension: {
      const refl::ExtensionRequest& ext = request.file_containing_extension();
      const pb::Descriptor* type = Pool().FindMessageTypeByName(ext.containing_type());
      if (type == nullptr) {
        return NotFound("no message type \"" + ext.containing_type() + "\" in this server");
      }
      const pb::FieldDescriptor* field = Pool().FindExtensionByNumber(type, ext.extension_number());
      if (field == nullptr) {
        return NotFound("message type \"" + ext.containing_type() + "\" has no extension " +
                        std::to_string(ext.extension_number()));
      }
      return Files(field->file(), response);
    }
    case Case::kAllExtensionNumbersOfType: {
      const std::string& name = request.all_extension_numbers_of_type();
      const pb::Descriptor* type = Pool().FindMessageTypeByName(name);
      if (type == nullptr) return NotFound("no message type \"" + name + "\" in this server");
      std::vector<const pb::FieldDescriptor*> extensions;
      Pool().FindAllExtensions(type, &extensions);
      refl::ExtensionNumberResponse* out = response.mutable_all_extension_numbers_response();
      out->set_base_type_name(name);
      for (const pb::FieldDescriptor* e : extensions) out->add_extension_number(e->number());
      return grpc::Status::OK;
    }
    case Case::MESSAGE_REQUEST_NOT_SET:
      break;
  }
  return {grpc::StatusCode::INVALID_ARGUMENT,
          "the request sets none of list_services, file_by_filename, file_containing_symbol, "
          "file_containing_extension, all_extension_numbers_of_type"};
}

// Registers the service when the server is built and gives it the server's
// own service list, the one v1alpha lists too (what ServerBuilder's
// reflection plugin does for v1alpha).
class ReflectionV1Plugin final : public grpc::ServerBuilderPlugin {
 public:
  explicit ReflectionV1Plugin(std::shared_ptr<ReflectionV1Service> service)
      : service_(std::move(service)) {}
  std::string name() override { return "valet_reflection_v1"; }
  void InitServer(grpc::ServerInitializer* si) override {
    si->RegisterService(service_);
    // The list is the server's own vector: the default health service is
    // added to it when the server starts, before any call is served.
    service_->SetServiceList(si->GetServiceList());
  }
  void Finish(grpc::ServerInitializer*) override {}
  void ChangeArguments(const std::string&, void*) override {}
  bool has_sync_methods() const override { return true; }

 private:
  std::shared_ptr<ReflectionV1Service> service_;
};

class ReflectionV1Option final : public grpc::ServerBuilderOption {
 public:
  explicit ReflectionV1Option(std::shared_ptr<ReflectionV1Service> service)
      : service_(std::move(service)) {}
  void UpdateArguments(grpc::ChannelArguments*) override {}
  void UpdatePlugins(std::vector<std::unique_ptr<grpc::ServerBuilderPlugin>>* plugins) override {
    plugins->push_back(std::make_unique<ReflectionV1Plugin>(service_));
  }

 private:
  std::shared_ptr<ReflectionV1Service> service_;
};

}  // namespace

grpc::Status ReflectionV1Service::ServerReflectionInfo(
    grpc::ServerContext*,
    grpc::ServerReaderWriter<refl::ServerReflectionResponse, refl::ServerReflectionRequest>*
        stream) {
  const std::vector<std::string> listed = services();
  refl::ServerReflectionRequest request;
  while (stream->Read(&request)) {
    refl::ServerReflectionResponse response;
    const grpc::Status status = Answer(request, listed, response);
    if (!status.ok()) {
      response.mutable_error_response()->set_error_code(status.error_code());
      response.mutable_error_response()->set_error_message(status.error_message());
    }
    response.set_valid_host(request.host());
    *response.mutable_original_request() = request;
    if (!stream->Write(response)) break;
  }
  return grpc::Status::OK;
}

std::vector<std::string> ReflectionV1Service::services() const {
  if (services_ == nullptr) return {};
  return *services_;
}

std::unique_ptr<grpc::ServerBuilderOption> MakeReflectionV1Option(
    std::shared_ptr<ReflectionV1Service> service) {
  return std::make_unique<ReflectionV1Option>(std::move(service));
}

Status CheckServicesResolvable(const std::vector<std::string>& services) {
  for (const std::string& name : services) {
    if (Pool().FindServiceByName(name) == nullptr) {
      return Status::Internal("reflection lists service " + name +
                              " but the server has no descriptor for it: link its generated "
                              ".pb.cc (proto/CMakeLists.txt)");
    }
  }
  return Status::Ok();
}

}  // namespace valet::rpc
