#include "server/config.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

namespace imap::server {
namespace {

TEST(ConfigTest, ParsesListenAddresses) {
  EXPECT_EQ(ParseListenAddress("127.0.0.1:7070"), (std::pair<std::string, uint16_t>{"127.0.0.1", 7070}));
  EXPECT_EQ(ParseListenAddress("[::1]:0"), (std::pair<std::string, uint16_t>{"::1", 0}));
  EXPECT_THROW(ParseListenAddress("localhost"), std::invalid_argument);
  EXPECT_THROW(ParseListenAddress("h:70000"), std::invalid_argument);
  EXPECT_THROW(ParseListenAddress("h:12x"), std::invalid_argument);
}

TEST(ConfigTest, TokenIsRequiredOffLoopback) {
  ServerConfig c;
  c.workers = 1;
  c.listen_host = "0.0.0.0";
  try {
    ValidateConfig(c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--token"), std::string::npos);
  }
  c.token = "s3cret";
  EXPECT_NO_THROW(ValidateConfig(c));
  c.listen_host = "127.0.0.1";
  c.token.clear();
  EXPECT_NO_THROW(ValidateConfig(c));
}

TEST(ConfigTest, CommandLineFlagsAndErrors) {
  const char* argv[] = {"imapd", "--listen", "127.0.0.1:0", "--workers", "3", "--queue-limit", "5",
                        "--max-request-bytes", "4096", "--request-timeout-ms", "250"};
  auto parsed = ParseCommandLine(static_cast<int>(std::size(argv)), const_cast<char**>(argv));
  ASSERT_TRUE(std::holds_alternative<ServerConfig>(parsed));
  const auto& c = std::get<ServerConfig>(parsed);
  EXPECT_EQ(c.listen_port, 0);
  EXPECT_EQ(c.workers, 3);
  EXPECT_EQ(c.queue_limit, 5);
  EXPECT_EQ(c.max_request_bytes, 4096u);
  EXPECT_EQ(c.request_timeout_ms, 250);
  EXPECT_EQ(c.models_root, DefaultModelsRoot());

  const char* bad[] = {"imapd", "--listen", "0.0.0.0:7070"};
  auto refused = ParseCommandLine(3, const_cast<char**>(bad));
  ASSERT_TRUE(std::holds_alternative<int>(refused));
  EXPECT_NE(std::get<int>(refused), 0);
}

TEST(ConfigTest, ConstantTimeEqualsComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals("s3cret", "s3cret"));
  EXPECT_TRUE(ConstantTimeEquals("", ""));
  EXPECT_FALSE(ConstantTimeEquals("s3cret", "s3cre"));   // a prefix
  EXPECT_FALSE(ConstantTimeEquals("s3cre", "s3cret"));
  EXPECT_FALSE(ConstantTimeEquals("s3cret", "S3cret"));  // first byte
  EXPECT_FALSE(ConstantTimeEquals("s3cret", "s3crex"));  // last byte
  EXPECT_FALSE(ConstantTimeEquals(std::string("a\0b", 3), std::string("a\0c", 3)));
  EXPECT_FALSE(ConstantTimeEquals("", "x"));
}

TEST(ConfigTest, MeshLimitFlagsAreParsedAndChecked) {
  const char* argv[] = {"imapd", "--max-mesh-triangles", "1000", "--max-mesh-vertices", "700"};
  auto parsed = ParseCommandLine(static_cast<int>(std::size(argv)), const_cast<char**>(argv));
  ASSERT_TRUE(std::holds_alternative<ServerConfig>(parsed));
  EXPECT_EQ(std::get<ServerConfig>(parsed).max_mesh_triangles, 1000);
  EXPECT_EQ(std::get<ServerConfig>(parsed).max_mesh_vertices, 700);
  EXPECT_EQ(ServerConfig{}.max_mesh_triangles, 2'000'000);
  ServerConfig bad;
  bad.max_mesh_triangles = 0;
  try {
    ValidateConfig(bad);
    ADD_FAILURE() << "--max-mesh-triangles 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--max-mesh-triangles"), std::string::npos) << e.what();
  }
  bad = ServerConfig{};
  bad.max_mesh_vertices = 2;
  EXPECT_THROW(ValidateConfig(bad), std::invalid_argument);
}

TEST(ConfigTest, NetworkLimitFlagsAreParsedAndChecked) {
  const char* argv[] = {"imapd",
                        "--listen", "127.0.0.1:0",
                        "--max-connections-per-ip", "4",
                        "--reserved-connections", "2",
                        "--max-buffered-bytes", "1000000",
                        "--max-request-bytes", "4096",
                        "--max-write-queue-bytes", "8192",
                        "--line-timeout-ms", "500",
                        "--max-auth-failures", "2",
                        "--auth-failures-per-minute", "7"};
  auto parsed = ParseCommandLine(static_cast<int>(std::size(argv)), const_cast<char**>(argv));
  ASSERT_TRUE(std::holds_alternative<ServerConfig>(parsed));
  const auto& c = std::get<ServerConfig>(parsed);
  EXPECT_EQ(c.max_connections_per_ip, 4);
  EXPECT_EQ(c.reserved_connections, 2);
  EXPECT_EQ(c.max_buffered_bytes, 1000000u);
  EXPECT_EQ(c.max_write_queue_bytes, 8192u);
  EXPECT_EQ(c.line_timeout_ms, 500);
  EXPECT_EQ(c.max_auth_failures, 2);
  EXPECT_EQ(c.auth_failures_per_minute, 7);

  ServerConfig bad;
  bad.workers = 1;
  bad.max_buffered_bytes = bad.max_request_bytes - 1;
  EXPECT_THROW(ValidateConfig(bad), std::invalid_argument);
  bad = ServerConfig{};
  bad.line_timeout_ms = 0;
  EXPECT_THROW(ValidateConfig(bad), std::invalid_argument);
  bad = ServerConfig{};
  bad.max_auth_failures = 0;
  EXPECT_THROW(ValidateConfig(bad), std::invalid_argument);
  // The reserve is at most a quarter of the connections.
  ServerConfig small;
  small.max_connections = 8;
  small.reserved_connections = 16;
  EXPECT_EQ(ReservedConnections(small), 2);
}

}  // namespace
}  // namespace imap::server
