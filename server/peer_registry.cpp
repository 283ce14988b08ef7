#include "server/peer_registry.h"

#include <algorithm>

namespace imap::server {

namespace {
constexpr auto kAuthWindow = std::chrono::minutes(1);

void Expire(std::deque<PeerRegistry::Clock::time_point>& failures, PeerRegistry::Clock::time_point now) {
  while (!failures.empty() && now - failures.front() >= kAuthWindow) failures.pop_front();
}
}  // namespace

PeerRegistry::PeerRegistry(const ServerConfig& config)
    : max_connections_(config.max_connections),
      max_per_address_(config.max_connections_per_ip),
      reserved_(ReservedConnections(config)),
      auth_failures_per_minute_(static_cast<std::size_t>(std::max(config.auth_failures_per_minute, 0))) {
  IMAP_CHECK_ARG(config.max_connections >= 1,
                 "max_connections must be >= 1, got " + std::to_string(config.max_connections));
  IMAP_CHECK_ARG(config.max_connections_per_ip >= 1,
                 "max_connections_per_ip must be >= 1, got " + std::to_string(config.max_connections_per_ip));
  IMAP_CHECK_ARG(config.auth_failures_per_minute >= 1,
                 "auth_failures_per_minute must be >= 1, got " + std::to_string(config.auth_failures_per_minute));
}

PeerRegistry::Slot PeerRegistry::TryAdmit(const std::string& address, std::string* why) {
  std::lock_guard lock(mutex_);
  const auto it = per_address_.find(address);
  const int held = it == per_address_.end() ? 0 : it->second;
  auto refuse = [&](std::string reason) -> Slot {
    if (why) *why = std::move(reason);
    return nullptr;
  };
  if (total_ >= max_connections_)
    return refuse(std::to_string(total_) + " connections open (--max-connections)");
  if (held >= max_per_address_)
    return refuse(std::to_string(held) + " connections open from " + address + " (--max-connections-per-ip)");
  if (held > 0 && total_ >= max_connections_ - reserved_)
    return refuse("only the " + std::to_string(reserved_) +
                  " connections reserved for new addresses are left (--reserved-connections)");
  ++total_;
  ++per_address_[address];
  auto self = shared_from_this();
  return Slot(static_cast<const void*>(this), [self, address](const void*) { self->Release(address); });
}

void PeerRegistry::Release(const std::string& address) {
  std::lock_guard lock(mutex_);
  --total_;
  const auto it = per_address_.find(address);
  if (it != per_address_.end() && --it->second <= 0) per_address_.erase(it);
}

int PeerRegistry::connections(const std::string& address) const {
  std::lock_guard lock(mutex_);
  const auto it = per_address_.find(address);
  return it == per_address_.end() ? 0 : it->second;
}

int PeerRegistry::connections() const {
  std::lock_guard lock(mutex_);
  return total_;
}

void PeerRegistry::RecordAuthFailure(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  auto& failures = auth_failures_[address];
  Expire(failures, now);
  failures.push_back(now);
  // Bounded memory per address: only the failures that can still block are kept.
  while (failures.size() > auth_failures_per_minute_) failures.pop_front();
  // Forget addresses whose failures have all expired (bounded memory across addresses).
  for (auto it = auth_failures_.begin(); it != auth_failures_.end();) {
    Expire(it->second, now);
    it = it->second.empty() ? auth_failures_.erase(it) : std::next(it);
  }
}

double PeerRegistry::AuthBlockedFor(const std::string& address, Clock::time_point now) {
  std::lock_guard lock(mutex_);
  const auto it = auth_failures_.find(address);
  if (it == auth_failures_.end()) return 0.0;
  Expire(it->second, now);
  if (it->second.size() < auth_failures_per_minute_) return 0.0;
  return std::chrono::duration<double>(it->second.front() + kAuthWindow - now).count();
}

}  // namespace imap::server
