#include "server/audit/audit_chain.h"

#include <openssl/evp.h>

#include <array>

namespace valet {
namespace {

void AppendField(std::string& out, std::string_view field) {
  out += std::to_string(field.size());
  out += ':';
  out += field;
  out += ';';
}

template <typename T>
void AppendOptional(std::string& out, const std::optional<T>& value) {
  if (!value) {
    out += "-;";
    return;
  }
  if constexpr (std::is_same_v<T, std::string>) {
    AppendField(out, *value);
  } else {
    AppendField(out, std::to_string(*value));
  }
}

std::string HexSha256(std::string_view data) {
  std::array<unsigned char, EVP_MAX_MD_SIZE> digest{};
  unsigned int length = 0;
  EVP_Digest(data.data(), data.size(), digest.data(), &length, EVP_sha256(), nullptr);
  static constexpr char kHex[] = "0123456789abcdef";
  std::string hex;
  hex.reserve(length * 2);
  for (unsigned int i = 0; i < length; ++i) {
    hex += kHex[digest[i] >> 4];
    hex += kHex[digest[i] & 0xf];
  }
  return hex;
}

}  // namespace

const std::string& GenesisHash() {
  static const std::string kGenesis(64, '0');
  return kGenesis;
}

std::string CanonicalContent(const AuditRecord& row) {
  std::string out = "valet-audit-v1;";
  AppendField(out, std::to_string(row.seq));
  AppendField(out, std::to_string(row.at_ms));
  AppendField(out, AuditKindName(row.kind));
  AppendOptional(out, row.car_id);
  AppendOptional(out, row.vertex_id);
  AppendOptional(out, row.grant_id);
  AppendOptional(out, row.request_id);
  AppendField(out, row.detail);
  // A field only rows with a path have: a row written before the path
  // column (migration 0006) keeps the content, and so the hash, it had.
  // Fields are length-prefixed, so the extra one cannot be confused with
  // the end of a row without it.
  if (!row.path.empty()) AppendField(out, FormatPath(row.path));
  return out;
}

std::string ChainHash(const std::string& prev_hash, const AuditRecord& row) {
  return HexSha256(prev_hash + CanonicalContent(row));
}

std::optional<ChainBreak> ChainVerifier::Feed(const AuditRecord& row) {
  const std::string at = "audit row " + std::to_string(row.seq);
  if (row.seq != last_seq_ + 1) {
    return ChainBreak{row.seq, at + ": expected seq " + std::to_string(last_seq_ + 1) +
                                   " (rows missing or reordered)"};
  }
  if (row.prev_hash != last_hash_) {
    return ChainBreak{row.seq, at + ": prev_hash does not match the hash of row " +
                                   std::to_string(last_seq_)};
  }
  if (ChainHash(row.prev_hash, row) != row.hash) {
    return ChainBreak{row.seq, at + ": content does not match its hash (row was altered)"};
  }
  last_seq_ = row.seq;
  last_hash_ = row.hash;
  return std::nullopt;
}

Result<std::optional<ChainBreak>> VerifyAuditChain(AuditSource& source) {
  ChainVerifier verifier;
  std::optional<ChainBreak> broken;
  Status read = source.ReadAudit(AuditQuery{}, [&](const AuditRecord& row) {
    broken = verifier.Feed(row);
    return !broken.has_value();
  });
  if (!read.ok()) return read;
  return broken;
}

}  // namespace valet
