// The parking manager's FleetPort over the RPC core: the ledger for views,
// reservations, leaving and audit rows; the Drive streams for commands.
// Called only on the manager's thread.
#ifndef VALET_SERVER_RPC_MANAGER_PORT_H_
#define VALET_SERVER_RPC_MANAGER_PORT_H_

#include "server/manager/fleet_port.h"
#include "server/rpc/rpc_core.h"

namespace valet::rpc {

class ManagerPort final : public FleetPort {
 public:
  explicit ManagerPort(RpcCore& core) : core_(core) {}

  LotView View() override;
  Status Dispatch(const std::string& car_id, VertexId target, const std::string& reason) override;
  Status Withdraw(const std::string& car_id, const std::string& reason) override;
  bool Tell(const std::string& car_id, CarCommand command, const std::string& reason) override;
  Status Leave(const std::string& car_id, Epoch epoch, const std::string& reason) override;
  void Audit(AuditKind kind, const std::optional<std::string>& car_id,
             std::optional<VertexId> vertex, const std::string& detail,
             const ManagerChange& state) override;
  void SaveState(const ManagerChange& state) override;
  int StopNewGrants(const std::string& reason) override;
  void LotStopped() override;

 private:
  RpcCore& core_;
};

}  // namespace valet::rpc

#endif  // VALET_SERVER_RPC_MANAGER_PORT_H_
