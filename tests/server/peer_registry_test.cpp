#include "server/peer_registry.h"

#include <gtest/gtest.h>

namespace imap::server {
namespace {

ServerConfig Limits(int max_connections, int per_ip, int reserved, int auth_per_minute = 30) {
  ServerConfig c;
  c.max_connections = max_connections;
  c.max_connections_per_ip = per_ip;
  c.reserved_connections = reserved;
  c.auth_failures_per_minute = auth_per_minute;
  return c;
}

TEST(PeerRegistryTest, OneAddressCannotTakeMoreThanItsCap) {
  auto peers = std::make_shared<PeerRegistry>(Limits(100, 3, 0));
  std::vector<PeerRegistry::Slot> held;
  for (int i = 0; i < 3; ++i) held.push_back(peers->TryAdmit("10.0.0.1", nullptr));
  for (const auto& s : held) EXPECT_TRUE(s);
  std::string why;
  EXPECT_FALSE(peers->TryAdmit("10.0.0.1", &why));
  EXPECT_NE(why.find("--max-connections-per-ip"), std::string::npos) << why;
  EXPECT_TRUE(peers->TryAdmit("10.0.0.2", nullptr));  // another address is served
  held.pop_back();                                     // a connection of .1 closes
  EXPECT_EQ(peers->connections("10.0.0.1"), 2);
  EXPECT_TRUE(peers->TryAdmit("10.0.0.1", nullptr));
}

TEST(PeerRegistryTest, ReservedPlacesGoToNewAddressesOnly) {
  auto peers = std::make_shared<PeerRegistry>(Limits(8, 100, 2));
  std::vector<PeerRegistry::Slot> held;
  for (int i = 0; i < 6; ++i) held.push_back(peers->TryAdmit("10.0.0.1", nullptr));
  std::string why;
  EXPECT_FALSE(peers->TryAdmit("10.0.0.1", &why));  // the last 2 are reserved
  EXPECT_NE(why.find("--reserved-connections"), std::string::npos) << why;
  auto fresh = peers->TryAdmit("10.0.0.9", nullptr);
  EXPECT_TRUE(fresh);
  EXPECT_FALSE(peers->TryAdmit("10.0.0.9", nullptr));  // it holds one now
  auto fresh2 = peers->TryAdmit("10.0.0.8", nullptr);
  EXPECT_TRUE(fresh2);
  EXPECT_FALSE(peers->TryAdmit("10.0.0.7", &why));  // all 8 taken
  EXPECT_NE(why.find("--max-connections"), std::string::npos) << why;
  EXPECT_EQ(peers->connections(), 8);
}

TEST(PeerRegistryTest, AuthFailuresBlockAnAddressForTheRestOfTheMinute) {
  auto peers = std::make_shared<PeerRegistry>(Limits(10, 10, 0, 3));
  const auto t0 = PeerRegistry::Clock::now();
  for (int i = 0; i < 2; ++i) peers->RecordAuthFailure("10.0.0.1", t0 + std::chrono::seconds(i));
  EXPECT_EQ(peers->AuthBlockedFor("10.0.0.1", t0 + std::chrono::seconds(2)), 0.0);
  peers->RecordAuthFailure("10.0.0.1", t0 + std::chrono::seconds(2));
  EXPECT_NEAR(peers->AuthBlockedFor("10.0.0.1", t0 + std::chrono::seconds(10)), 50.0, 1e-6);
  EXPECT_EQ(peers->AuthBlockedFor("10.0.0.2", t0 + std::chrono::seconds(10)), 0.0);  // per address
  EXPECT_EQ(peers->AuthBlockedFor("10.0.0.1", t0 + std::chrono::seconds(61)), 0.0);  // the oldest expired
}

TEST(PeerRegistryTest, ZeroLimitsAreRefused) {
  EXPECT_THROW(PeerRegistry(Limits(0, 1, 0)), imap::InvalidArgument);
  EXPECT_THROW(PeerRegistry(Limits(1, 0, 0)), imap::InvalidArgument);
  EXPECT_THROW(PeerRegistry(Limits(1, 1, 0, 0)), imap::InvalidArgument);
  EXPECT_THROW(ByteBudget(0), imap::InvalidArgument);
}

TEST(ByteBudgetTest, TakesOnlyWhatFits) {
  ByteBudget budget(100);
  EXPECT_TRUE(budget.TryTake(60));
  EXPECT_FALSE(budget.TryTake(41));
  EXPECT_TRUE(budget.TryTake(40));
  EXPECT_FALSE(budget.TryTake(1));
  budget.Give(50);
  EXPECT_EQ(budget.used(), 50u);
  EXPECT_FALSE(budget.TryTake(static_cast<std::size_t>(-1)));  // no overflow
  budget.Take(80);                                               // replies go out regardless
  EXPECT_EQ(budget.used(), 130u);
}

}  // namespace
}  // namespace imap::server
