// A server-reflection client that does what grpcurl does: list services, ask
// for the file that defines a symbol, and build a descriptor pool from the
// files the server sends, so a test can see whether a listed name resolves
// to a usable service with request and response types. One template serves
// grpc.reflection.v1 and v1alpha (the same messages in two packages).
#ifndef VALET_TESTS_SERVER_RPC_REFLECTION_CLIENT_H_
#define VALET_TESTS_SERVER_RPC_REFLECTION_CLIENT_H_

#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>
#include <google/protobuf/descriptor_database.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "common/status.h"

namespace valet::testing {

// `Api` is a namespace's worth of generated types, given as a traits struct:
// Service (the generated service class), Request, Response.
template <class Api>
class ReflectionClient {
 public:
  explicit ReflectionClient(const std::shared_ptr<grpc::Channel>& channel)
      : stub_(Api::Service::NewStub(channel)) {
    context_.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
    stream_ = stub_->ServerReflectionInfo(&context_);
  }
  ~ReflectionClient() {
    stream_->WritesDone();
    (void)stream_->Finish();
  }

  Result<std::vector<std::string>> ListServices() {
    typename Api::Request request;
    request.set_list_services("");
    auto response = Ask(request);
    if (!response.ok()) return response.status();
    std::vector<std::string> names;
    for (const auto& s : response->list_services_response().service()) names.push_back(s.name());
    return names;
  }

  // Asks the server for the file defining `symbol` and adds that file and
  // its imports to this client's pool. The error is the server's answer
  // (NOT_FOUND for an unknown symbol) or a file the pool cannot take.
  Status FileContainingSymbol(const std::string& symbol) {
    typename Api::Request request;
    request.set_file_containing_symbol(symbol);
    auto response = Ask(request);
    if (!response.ok()) return response.status();
    if (!response->has_file_descriptor_response()) {
      return Status::Internal("reply to file_containing_symbol " + symbol + " has no files");
    }
    for (const std::string& bytes : response->file_descriptor_response().file_descriptor_proto()) {
      google::protobuf::FileDescriptorProto file;
      if (!file.ParseFromString(bytes)) return Status::Internal("unparsable file descriptor");
      if (!added_.insert(file.name()).second) continue;
      if (!files_.Add(file)) return Status::Internal("file " + file.name() + " refused");
    }
    return Status::Ok();
  }

  // Built lazily from the files received so far, imports first.
  const google::protobuf::DescriptorPool& pool() const { return pool_; }

 private:
  Result<typename Api::Response> Ask(const typename Api::Request& request) {
    if (!stream_->Write(request)) return Status::Unavailable("reflection stream closed");
    typename Api::Response response;
    if (!stream_->Read(&response)) return Status::Unavailable("reflection stream ended");
    if (response.has_error_response()) {
      return Status(static_cast<Code>(response.error_response().error_code()),
                    response.error_response().error_message());
    }
    return response;
  }

  std::unique_ptr<typename Api::Service::Stub> stub_;
  grpc::ClientContext context_;
  std::unique_ptr<grpc::ClientReaderWriter<typename Api::Request, typename Api::Response>> stream_;
  std::set<std::string> added_;
  google::protobuf::SimpleDescriptorDatabase files_;
  google::protobuf::DescriptorPool pool_{&files_};
};

}  // namespace valet::testing

#endif  // VALET_TESTS_SERVER_RPC_REFLECTION_CLIENT_H_
