// The manual cannot drift from the server: every grpcurl command in
// docs/*.md and README.md is read as the shell would pass it, and checked
// against a running valet-server through reflection v1, as grpcurl would
// resolve it: `list SYMBOL` and `describe SYMBOL` name something the server
// describes, SERVICE/METHOD names a method of a listed service, and the -d
// body parses (protobuf's JSON parser, unknown fields refused as grpcurl
// does) into that method's request type.
#include <google/protobuf/dynamic_message.h>
#include <google/protobuf/util/json_util.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "grpc/reflection/v1/reflection.grpc.pb.h"
#include "tests/docs/grpcurl_commands.h"
#include "tests/server/rpc/reflection_client.h"
#include "tests/server/rpc/rpc_fixture.h"

namespace valet::testing {
namespace {

namespace pb = google::protobuf;

struct ReflectionV1 {
  using Service = grpc::reflection::v1::ServerReflection;
  using Request = grpc::reflection::v1::ServerReflectionRequest;
  using Response = grpc::reflection::v1::ServerReflectionResponse;
};

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// README.md and every docs/*.md, by path relative to the source tree.
std::vector<std::string> ManualPages() {
  std::vector<std::string> pages = {"README.md"};
  const std::filesystem::path docs = std::filesystem::path(VALET_SOURCE_DIR) / "docs";
  for (const auto& entry : std::filesystem::directory_iterator(docs)) {
    if (entry.path().extension() == ".md") pages.push_back("docs/" + entry.path().filename().string());
  }
  std::sort(pages.begin(), pages.end());
  return pages;
}

std::vector<GrpcurlCommand> ManualCommands() {
  std::vector<GrpcurlCommand> all;
  for (const std::string& page : ManualPages()) {
    auto found = FindGrpcurlCommands(page, ReadFile(std::filesystem::path(VALET_SOURCE_DIR) / page));
    all.insert(all.end(), found.begin(), found.end());
  }
  return all;
}

TEST(GrpcurlCommandsTest, ReadsCodeLinesOnlyWithContinuationsJoined) {
  const std::string page =
      "grpcurl needs -plaintext here (prose, not a command)\n"
      "\n"
      "    grpcurl -plaintext $A valet.v1.Admin/GetLot   # a comment\n"
      "```console\n"
      "$ grpcurl -plaintext -d '{\"car_id\": \"car-1\"}' \\\n"
      "    127.0.0.1:50051 valet.v1.Admin/DropOff\n"
      "```\n";
  const auto commands = FindGrpcurlCommands("p.md", page);
  ASSERT_EQ(commands.size(), 2u);
  EXPECT_EQ(commands[0].where, "p.md:3");
  EXPECT_EQ(commands[1].where, "p.md:5");
  auto words = ShellWords(commands[1].text);
  ASSERT_TRUE(words.ok()) << words.status().ToString();
  EXPECT_EQ(*words, (std::vector<std::string>{"grpcurl", "-plaintext", "-d",
                                              "{\"car_id\": \"car-1\"}", "127.0.0.1:50051",
                                              "valet.v1.Admin/DropOff"}));
}

TEST(GrpcurlCommandsTest, ShellWordsLikeTheShell) {
  auto words = ShellWords(
      R"(grpcurl -d '{"since_ms": "'$(date -d '15 min ago' +%s%3N)'"}' -H "a: $T \"q\"" x | grep y)");
  ASSERT_TRUE(words.ok()) << words.status().ToString();
  EXPECT_EQ(*words, (std::vector<std::string>{"grpcurl", "-d", "{\"since_ms\": \"0\"}", "-H",
                                              "a: $T \"q\"", "x"}));
  EXPECT_EQ(ShellWords("grpcurl -d '{").status().code(), Code::kInvalidArgument);
}

TEST(GrpcurlCommandsTest, ParsesTheThreeKindsAndRefusesUnknownFlags) {
  auto call = ParseGrpcurl({"grpcurl", "-plaintext", "-d", "{}", "a:1", "valet.v1.Admin/Pause"});
  ASSERT_TRUE(call.ok()) << call.status().ToString();
  EXPECT_EQ(call->verb, "call");
  EXPECT_EQ(call->service, "valet.v1.Admin");
  EXPECT_EQ(call->method, "Pause");
  EXPECT_EQ(call->data, "{}");
  auto describe = ParseGrpcurl({"grpcurl", "-cacert", "ca.pem", "a:1", "describe", "x.Y"});
  ASSERT_TRUE(describe.ok()) << describe.status().ToString();
  EXPECT_EQ(describe->verb, "describe");
  EXPECT_EQ(describe->symbol, "x.Y");
  EXPECT_FALSE(describe->data.has_value());
  const auto unknown = ParseGrpcurl({"grpcurl", "-bogus", "v", "a:1", "list"});
  EXPECT_EQ(unknown.status().code(), Code::kInvalidArgument);
  EXPECT_NE(unknown.status().message().find("-bogus"), std::string::npos);
  EXPECT_FALSE(ParseGrpcurl({"grpcurl", "a:1", "GetLot"}).ok());  // neither / nor .
}

class GrpcurlDocsTest : public RpcTest {};

TEST_F(GrpcurlDocsTest, EveryCommandResolvesAndItsBodyParses) {
  const std::vector<GrpcurlCommand> commands = ManualCommands();
  // operating.md and valetctl.md show every Admin call: far more than this.
  ASSERT_GE(commands.size(), 40u) << "the grpcurl lines were not found";
  StartServer();
  ReflectionClient<ReflectionV1> reflection(channel_);
  int calls_checked = 0;
  int bodies_checked = 0;
  for (const GrpcurlCommand& command : commands) {
    SCOPED_TRACE(command.where + ": " + command.text);
    auto words = ShellWords(command.text);
    ASSERT_TRUE(words.ok()) << words.status().ToString();
    auto call = ParseGrpcurl(*words);
    if (!call.ok()) {
      ADD_FAILURE() << call.status().ToString();
      continue;
    }
    if (call->verb != "call") {
      if (call->symbol.empty()) continue;  // a bare list
      const Status found = reflection.FileContainingSymbol(call->symbol);
      EXPECT_TRUE(found.ok()) << call->verb << " " << call->symbol << ": " << found.ToString();
      continue;
    }
    const Status found = reflection.FileContainingSymbol(call->service);
    if (!found.ok()) {
      ADD_FAILURE() << "reflection does not resolve " << call->service << ": "
                    << found.ToString();
      continue;
    }
    const pb::ServiceDescriptor* service = reflection.pool().FindServiceByName(call->service);
    ASSERT_NE(service, nullptr);
    const pb::MethodDescriptor* method = service->FindMethodByName(call->method);
    if (method == nullptr) {
      ADD_FAILURE() << call->service << " has no method " << call->method;
      continue;
    }
    ++calls_checked;
    if (!call->data.has_value()) continue;  // grpcurl sends an empty request
    pb::DynamicMessageFactory factory(&reflection.pool());
    std::unique_ptr<pb::Message> request(factory.GetPrototype(method->input_type())->New());
    const auto parsed = pb::util::JsonStringToMessage(*call->data, request.get());
    EXPECT_TRUE(parsed.ok()) << "-d " << *call->data << " is not a "
                             << method->input_type()->full_name() << ": " << parsed.ToString();
    ++bodies_checked;
  }
  EXPECT_GE(calls_checked, 30);
  EXPECT_GE(bodies_checked, 20);
}

}  // namespace
}  // namespace valet::testing
