#include "server/store/open_store.h"

#include "server/store/pg_store.h"
#include "server/store/sqlite_store.h"

namespace valet {

bool IsPostgresSpec(const std::string& spec) { return pg::IsUri(spec); }

std::string DescribeStore(const std::string& spec) {
  return IsPostgresSpec(spec) ? pg::Redact(spec) : spec;
}

Result<std::unique_ptr<Store>> OpenStore(const std::string& spec) {
  if (IsPostgresSpec(spec)) {
    VALET_ASSIGN_OR_RETURN(auto store, PgStore::Open(spec));
    return std::unique_ptr<Store>(std::move(store));
  }
  VALET_ASSIGN_OR_RETURN(auto store, SqliteStore::Open(spec));
  return std::unique_ptr<Store>(std::move(store));
}

Result<std::unique_ptr<AuditSource>> OpenAuditSource(const std::string& spec) {
  if (IsPostgresSpec(spec)) {
    VALET_ASSIGN_OR_RETURN(auto source, PgAuditSource::Open(spec));
    return std::unique_ptr<AuditSource>(std::move(source));
  }
  VALET_ASSIGN_OR_RETURN(auto source, SqliteAuditSource::Open(spec));
  return std::unique_ptr<AuditSource>(std::move(source));
}

}  // namespace valet
