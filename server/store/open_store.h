// Which backend a --db value names: a libpq URI (postgresql://… or
// postgres://…) selects PostgreSQL, anything else is a SQLite file path.
// valet-server, valetctl's offline commands, tests and benches open their
// store through here, so every one of them takes either.
#ifndef VALET_SERVER_STORE_OPEN_STORE_H_
#define VALET_SERVER_STORE_OPEN_STORE_H_

#include <memory>
#include <string>

#include "common/status.h"
#include "server/audit/audit_source.h"
#include "server/store/store.h"

namespace valet {

bool IsPostgresSpec(const std::string& spec);

// Opens (creating a SQLite file if needed) and migrates the store.
Result<std::unique_ptr<Store>> OpenStore(const std::string& spec);

// A reader of a migrated store on its own connection.
Result<std::unique_ptr<AuditSource>> OpenAuditSource(const std::string& spec);

// `spec` fit for messages and logs: a URI's password is replaced by ***.
std::string DescribeStore(const std::string& spec);

}  // namespace valet

#endif  // VALET_SERVER_STORE_OPEN_STORE_H_
