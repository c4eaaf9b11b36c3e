#include "server/rpc/standby_server.h"

#include <grpcpp/health_check_service_interface.h>

#include "server/rpc/valet_server.h"

namespace valet::rpc {

std::string StandbyMessage(const std::string& active) {
  return "valet-server standby: " +
         (active.empty() ? std::string("no active yet; retry shortly")
                         : "the active is at " + active);
}

// Every method no registered service has (the health service is the only
// one registered): UNAVAILABLE at once, naming the active.
class StandbyServer::Redirect final : public grpc::CallbackGenericService {
 public:
  void SetActive(const std::string& address) {
    std::lock_guard lock(mu_);
    active_ = address;
  }

  grpc::ServerGenericBidiReactor* CreateReactor(grpc::GenericCallbackServerContext*) override {
    class Refuse final : public grpc::ServerGenericBidiReactor {
     public:
      explicit Refuse(std::string message) {
        Finish(grpc::Status(grpc::StatusCode::UNAVAILABLE, std::move(message)));
      }
      void OnDone() override { delete this; }
    };
    std::lock_guard lock(mu_);
    return new Refuse(StandbyMessage(active_));
  }

 private:
  std::mutex mu_;
  std::string active_;
};

Result<std::unique_ptr<StandbyServer>> StandbyServer::Start(const std::string& listen,
                                                            const SecurityConfig& security) {
  VALET_ASSIGN_OR_RETURN(auto credentials, ServingCredentials(security));
  std::unique_ptr<StandbyServer> s(new StandbyServer());
  s->redirect_ = std::make_unique<Redirect>();
  grpc::EnableDefaultHealthCheckService(true);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(listen, credentials, &s->port_);
  builder.RegisterCallbackGenericService(s->redirect_.get());
  s->server_ = builder.BuildAndStart();
  if (!s->server_ || s->port_ == 0) {
    return Status::Unavailable("cannot listen on " + listen +
                               " (in use, or not an address:port); pick another with --listen");
  }
  grpc::HealthCheckServiceInterface* health = s->server_->GetHealthCheckService();
  health->SetServingStatus(false);
  health->SetServingStatus("valet.v1.Fleet", false);
  health->SetServingStatus("valet.v1.Admin", false);
  return s;
}

void StandbyServer::SetActive(const std::string& address) { redirect_->SetActive(address); }

StandbyServer::~StandbyServer() {
  if (server_) {
    server_->Shutdown(std::chrono::system_clock::now());
    server_->Wait();
  }
}

}  // namespace valet::rpc
