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
    auto store = PgStore::Open(spec);
    if (!store.ok()) return store.status();
    return std::unique_ptr<Store>(std::move(store).value());
  }
  auto store = SqliteStore::Open(spec);
  if (!store.ok()) return store.status();
  return std::unique_ptr<Store>(std::move(store).value());
}

Result<std::unique_ptr<AuditSource>> OpenAuditSource(const std::string& spec) {
  if (IsPostgresSpec(spec)) {
    auto source = PgAuditSource::Open(spec);
    if (!source.ok()) return source.status();
    return std::unique_ptr<AuditSource>(std::move(source).value());
  }
  auto source = SqliteAuditSource::Open(spec);
  if (!source.ok()) return source.status();
  return std::unique_ptr<AuditSource>(std::move(source).value());
}

}  // namespace valet
