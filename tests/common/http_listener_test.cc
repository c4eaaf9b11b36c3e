#include "common/http_listener.h"

#include <gtest/gtest.h>
#include <httplib.h>

#include <chrono>
#include <future>
#include <string>
#include <thread>
#include <vector>

namespace valet {
namespace {

using namespace std::chrono_literals;

const HostPort kAnyLoopbackPort{"127.0.0.1", 0};

void Hello(httplib::Server& s, int) {
  s.Get("/hello", [](const httplib::Request&, httplib::Response& res) {
    res.set_content("hello", "text/plain");
  });
}

// Runs `body` on a thread of its own and fails if it has not returned
// within `limit`: a Stop that was lost would otherwise hang the test until
// CTest kills it, without saying which step hung. A hung body is detached
// (the process exits with the failure).
void FinishesWithin(std::chrono::seconds limit, const std::string& what,
                    std::function<void()> body) {
  std::packaged_task<void()> task(std::move(body));
  std::future<void> done = task.get_future();
  std::thread runner(std::move(task));
  if (done.wait_for(limit) != std::future_status::ready) {
    runner.detach();
    FAIL() << what << " did not return within " << limit.count() << " s";
  }
  runner.join();
}

TEST(HttpListener, StopRightAfterStartReturnsEveryTime) {
  // The old MetricsEndpoint (stop() then join() with no wait for the
  // listen loop) hung here: cpp-httplib's stop() before the loop runs is
  // lost. Many rounds, so the stop lands before, at and after the loop's
  // start.
  FinishesWithin(60s, "Start then Stop, 500 times", [] {
    for (int i = 0; i < 500; ++i) {
      auto l = HttpListener::Start(kAnyLoopbackPort, Hello);
      ASSERT_TRUE(l.ok()) << l.status().ToString();
      (*l)->Stop();
    }
  });
}

TEST(HttpListener, DestroyingRightAfterStartReturnsEveryTime) {
  FinishesWithin(60s, "Start then destroy, 500 times", [] {
    for (int i = 0; i < 500; ++i) {
      auto l = HttpListener::Start(kAnyLoopbackPort, Hello);
      ASSERT_TRUE(l.ok()) << l.status().ToString();
    }
  });
}

TEST(HttpListener, ServesTheRoutesOnTheBoundPortUntilStopped) {
  int seen_port = -1;
  auto l = HttpListener::Start(kAnyLoopbackPort, [&seen_port](httplib::Server& s, int port) {
    seen_port = port;
    Hello(s, port);
  });
  ASSERT_TRUE(l.ok()) << l.status().ToString();
  const int port = (*l)->port();
  ASSERT_GT(port, 0);
  EXPECT_EQ(seen_port, port);  // the routes knew the port before serving

  httplib::Client client("127.0.0.1", port);
  auto res = client.Get("/hello");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->body, "hello");

  FinishesWithin(10s, "Stop twice", [&l] {
    (*l)->Stop();
    (*l)->Stop();  // a second Stop is a no-op
  });
  httplib::Client after("127.0.0.1", port);
  after.set_connection_timeout(1s);
  EXPECT_FALSE(after.Get("/hello")) << "still serving after Stop";
}

TEST(HttpListener, StopsFromSeveralThreadsAtOnce) {
  FinishesWithin(60s, "concurrent Stops, 100 times", [] {
    for (int i = 0; i < 100; ++i) {
      auto l = HttpListener::Start(kAnyLoopbackPort, Hello);
      ASSERT_TRUE(l.ok()) << l.status().ToString();
      HttpListener& listener = **l;
      std::vector<std::thread> stoppers;
      for (int t = 0; t < 3; ++t) stoppers.emplace_back([&listener] { listener.Stop(); });
      for (std::thread& t : stoppers) t.join();
    }
  });
}

TEST(HttpListener, APortInUseIsRefusedAsUnavailable) {
  auto first = HttpListener::Start(kAnyLoopbackPort, Hello);
  ASSERT_TRUE(first.ok()) << first.status().ToString();
  const int port = (*first)->port();
  auto second = HttpListener::Start(HostPort{"127.0.0.1", port}, Hello);
  ASSERT_FALSE(second.ok());
  EXPECT_EQ(second.status().code(), Code::kUnavailable);
  EXPECT_NE(second.status().message().find("127.0.0.1:" + std::to_string(port)),
            std::string::npos)
      << second.status().message();
}

TEST(ParseHostPort, ReadsHostAndPortAndRefusesTheRest) {
  auto v4 = ParseHostPort("127.0.0.1:9464", "--x", "127.0.0.1:1");
  ASSERT_TRUE(v4.ok());
  EXPECT_EQ(v4->host, "127.0.0.1");
  EXPECT_EQ(v4->port, 9464);
  auto v6 = ParseHostPort("[::1]:0", "--x", "127.0.0.1:1");
  ASSERT_TRUE(v6.ok());
  EXPECT_EQ(v6->host, "::1");
  EXPECT_EQ(v6->port, 0);
  for (const char* bad : {"9464", "127.0.0.1:", "127.0.0.1:x", "127.0.0.1:70000", ":9464",
                          "127.0.0.1:-1"}) {
    auto r = ParseHostPort(bad, "--metrics-listen", "127.0.0.1:9464");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().code(), Code::kInvalidArgument) << bad;
    EXPECT_EQ(r.status().message(), std::string("--metrics-listen '") + bad +
                                        "' is not HOST:PORT (for example 127.0.0.1:9464)");
  }
}

}  // namespace
}  // namespace valet
