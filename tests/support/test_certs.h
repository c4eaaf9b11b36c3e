// A throwaway PKI for the TLS tests, made at test time with the openssl CLI
// (EC P-256 keys: a few milliseconds each): a CA; a server certificate for
// IP:127.0.0.1 and DNS:localhost; client certificates CN=car-1, CN=car-2,
// CN=car-0 and CN=operator; and a second, untrusted CA with a CN=car-1
// client certificate of its own. docs/operating.md shows the same commands.
#ifndef VALET_TESTS_SUPPORT_TEST_CERTS_H_
#define VALET_TESTS_SUPPORT_TEST_CERTS_H_

#include <map>
#include <string>

namespace valet::testing {

struct CertPair {
  std::string cert;  // PEM file paths
  std::string key;
};

struct TestCerts {
  std::string ca;  // the trusted CA's certificate
  CertPair server;
  std::map<std::string, CertPair> clients;  // by common name
  std::string rogue_ca;                     // a CA the server does not trust
  CertPair rogue_car1;                      // CN=car-1, signed by rogue_ca

  const CertPair& client(const std::string& cn) const { return clients.at(cn); }
};

// Writes everything under `dir`. False, with `why` (openssl's own output),
// when a command fails or openssl is missing (scripts/install-deps has it).
bool MakeTestCerts(const std::string& dir, TestCerts* out, std::string* why);

}  // namespace valet::testing

#endif  // VALET_TESTS_SUPPORT_TEST_CERTS_H_
