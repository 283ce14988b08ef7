#include "clients/client.h"

#include <boost/asio/connect.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/read_until.hpp>
#include <boost/asio/streambuf.hpp>
#include <boost/asio/write.hpp>
#include <deque>
#include <fstream>
#include <map>
#include <sstream>

#include "protocol/error_codes.h"

namespace imap {

namespace asio = boost::asio;
using asio::ip::tcp;

struct Client::Impl {
  explicit Impl(ClientOptions o) : options(std::move(o)), socket(io) {}

  ClientOptions options;
  asio::io_context io;
  tcp::socket socket;
  std::string buffer;  // bytes read past the last line
  int64_t next_id = 1;
  std::deque<protocol::Response> stashed;  // replies read while waiting for another id

  // Runs the io_context until `done` or the timeout (0 = none); false on timeout.
  bool RunUntil(const bool& done, std::chrono::milliseconds timeout) {
    io.restart();
    if (timeout.count() <= 0) {
      while (!done && io.run_one() > 0) {
      }
    } else {
      const auto until = std::chrono::steady_clock::now() + timeout;
      while (!done && io.run_one_until(until) > 0) {
      }
    }
    if (done) return true;
    boost::system::error_code ignored;
    socket.cancel(ignored);
    io.restart();
    io.run();  // let the cancelled operation complete
    return false;
  }

  void Connect() {
    tcp::resolver resolver(io);
    boost::system::error_code ec;
    const auto endpoints = resolver.resolve(options.host, std::to_string(options.port), ec);
    if (ec) throw ConnectionError("cannot resolve " + options.host + ": " + ec.message());
    bool done = false;
    boost::system::error_code connect_ec;
    asio::async_connect(socket, endpoints, [&](const boost::system::error_code& e, const tcp::endpoint&) {
      connect_ec = e;
      done = true;
    });
    if (!RunUntil(done, options.connect_timeout))
      throw ConnectionError("connect to " + options.host + ":" + std::to_string(options.port) + " timed out");
    if (connect_ec)
      throw ConnectionError("cannot connect to " + options.host + ":" + std::to_string(options.port) + ": " +
                            connect_ec.message());
    socket.set_option(tcp::no_delay(true), ec);
  }

  void WriteLine(std::string_view line) {
    std::string out(line);
    if (out.empty() || out.back() != '\n') out.push_back('\n');
    boost::system::error_code ec;
    asio::write(socket, asio::buffer(out), ec);
    if (ec) throw ConnectionError("write failed: " + ec.message());
  }

  std::string ReadLine() {
    bool done = false;
    boost::system::error_code read_ec;
    std::size_t n = 0;
    asio::async_read_until(socket, asio::dynamic_buffer(buffer, options.max_line_bytes + 1), '\n',
                           [&](const boost::system::error_code& e, std::size_t bytes) {
                             read_ec = e;
                             n = bytes;
                             done = true;
                           });
    if (!RunUntil(done, options.reply_timeout)) throw ConnectionError("no reply within the reply timeout");
    if (read_ec == asio::error::eof) throw ConnectionError("the server closed the connection");
    if (read_ec == asio::error::not_found) throw ConnectionError("reply line longer than max_line_bytes");
    if (read_ec) throw ConnectionError("read failed: " + read_ec.message());
    std::string line = buffer.substr(0, n - 1);
    buffer.erase(0, n);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    return line;
  }

  protocol::Response ReadResponse() {
    if (!stashed.empty()) {
      protocol::Response r = std::move(stashed.front());
      stashed.pop_front();
      return r;
    }
    std::string line = ReadLine();
    Json message = Json::parse(line, nullptr, /*allow_exceptions=*/false);
    // Server notifications (Progress, for a request sent with "progress": true) carry a method
    // and no id: they are not replies, and are skipped.
    while (message.is_object() && message.contains("method") && !message.contains("id")) {
      line = ReadLine();
      message = Json::parse(line, nullptr, /*allow_exceptions=*/false);
    }
    if (message.is_discarded()) throw ConnectionError("the server sent invalid JSON: " + line.substr(0, 200));
    std::string why;
    auto response = protocol::ParseResponse(message, &why);
    if (!response) throw ConnectionError("the server sent a non-response (" + why + "): " + line.substr(0, 200));
    return std::move(*response);
  }

  Json Request(int64_t id, std::string_view method, Json params, std::optional<double> timeout_ms) const {
    Json req = protocol::MakeRequest(id, method, std::move(params));
    if (!options.token.empty()) req["auth"] = options.token;
    if (timeout_ms) req["timeout_ms"] = *timeout_ms;
    return req;
  }
};

namespace {
Json ResultOrThrow(protocol::Response&& r) {
  if (r.error) throw RpcError(r.error->code, r.error->message, r.error->data);
  return std::move(*r.result);
}

}  // namespace

protocol::ObjectSpec ObjectFromLocalFile(const std::string& path) {
  const auto dot = path.rfind('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != "stl" && ext != "obj" && ext != "ply" && ext != "off" && ext != "glb")
    throw std::runtime_error(path + ": unsupported mesh extension (stl, obj, ply, off, glb)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::ostringstream bytes;
  bytes << in.rdbuf();
  protocol::ObjectSpec spec;
  spec.kind = protocol::ObjectSpec::Kind::kData;
  spec.data = bytes.str();
  spec.format = ext;
  return spec;
}

Client::Client(ClientOptions options) : impl_(std::make_unique<Impl>(std::move(options))) { impl_->Connect(); }
Client::~Client() = default;
Client::Client(Client&&) noexcept = default;
Client& Client::operator=(Client&&) noexcept = default;

const ClientOptions& Client::options() const { return impl_->options; }

int64_t Client::send(std::string_view method, Json params, std::optional<double> timeout_ms) {
  const int64_t id = impl_->next_id++;
  impl_->WriteLine(protocol::ToLine(impl_->Request(id, method, std::move(params), timeout_ms)));
  return id;
}

protocol::Response Client::receive() { return impl_->ReadResponse(); }

Json Client::call(std::string_view method, Json params, std::optional<double> timeout_ms) {
  const int64_t id = send(method, std::move(params), timeout_ms);
  // Replies to earlier pipelined sends may come first: keep them for receive().
  std::deque<protocol::Response> others;
  for (;;) {
    protocol::Response r = impl_->ReadResponse();
    if (r.id == Json(id)) {
      for (auto it = others.rbegin(); it != others.rend(); ++it) impl_->stashed.push_front(std::move(*it));
      return ResultOrThrow(std::move(r));
    }
    if (r.id.is_null() && r.error)  // a connection-level error (e.g. request too large)
      throw RpcError(r.error->code, r.error->message, r.error->data);
    others.push_back(std::move(r));
  }
}

std::vector<Outcome> Client::call_many(const std::vector<Call>& calls, std::size_t window) {
  if (window == 0) window = 1;
  std::vector<Outcome> outcomes(calls.size());
  std::map<int64_t, std::size_t> pending;  // id -> index
  std::size_t next = 0;
  while (next < calls.size() || !pending.empty()) {
    while (next < calls.size() && pending.size() < window) {
      pending[send(calls[next].method, calls[next].params, calls[next].timeout_ms)] = next;
      ++next;
    }
    protocol::Response r = impl_->ReadResponse();
    if (!r.id.is_number_integer() || !pending.count(r.id.get<int64_t>())) {
      if (r.error) throw RpcError(r.error->code, r.error->message, r.error->data);
      throw ConnectionError("reply with an unexpected id " + r.id.dump());
    }
    const auto it = pending.find(r.id.get<int64_t>());
    outcomes[it->second] = Outcome{std::move(r.result), std::move(r.error)};
    pending.erase(it);
  }
  return outcomes;
}

protocol::StatusResult Client::status(std::optional<double> timeout_ms) {
  return protocol::DecodeStatusResult(call("Status", protocol::Encode(protocol::StatusRequest{}), timeout_ms));
}

protocol::ScenesResult Client::scenes(std::optional<double> timeout_ms) {
  return protocol::DecodeScenesResult(call("Scenes", protocol::Encode(protocol::ScenesRequest{}), timeout_ms));
}

protocol::GraspPlanResult Client::grasp_plan(const protocol::GraspPlanRequest& request, std::optional<double> timeout_ms) {
  return protocol::DecodeGraspPlanResult(call("GraspPlan", protocol::Encode(request), timeout_ms));
}

protocol::PlanPathResult Client::plan_path(const protocol::PlanPathRequest& request, std::optional<double> timeout_ms) {
  return protocol::DecodePlanPathResult(call("PlanPath", protocol::Encode(request), timeout_ms));
}

protocol::PickPlaceResult Client::pick_place(const protocol::PickPlaceRequest& request, std::optional<double> timeout_ms) {
  return protocol::DecodePickPlaceResult(call("PickPlace", protocol::Encode(request), timeout_ms));
}

protocol::HandOverResult Client::hand_over(const protocol::HandOverRequest& request, std::optional<double> timeout_ms) {
  return protocol::DecodeHandOverResult(call("HandOver", protocol::Encode(request), timeout_ms));
}

protocol::LoadSceneResult Client::load_scene(const protocol::LoadSceneRequest& request, std::optional<double> timeout_ms) {
  return protocol::DecodeLoadSceneResult(call("LoadScene", protocol::Encode(request), timeout_ms));
}

protocol::UpdateSceneResult Client::update_scene(const protocol::UpdateSceneRequest& request,
                                                 std::optional<double> timeout_ms) {
  return protocol::DecodeUpdateSceneResult(call("UpdateScene", protocol::Encode(request), timeout_ms));
}

protocol::UnloadSceneResult Client::unload_scene(const protocol::UnloadSceneRequest& request,
                                                 std::optional<double> timeout_ms) {
  return protocol::DecodeUnloadSceneResult(call("UnloadScene", protocol::Encode(request), timeout_ms));
}

protocol::InspectResult Client::inspect(const protocol::InspectRequest& request, std::optional<double> timeout_ms) {
  return protocol::DecodeInspectResult(call("Inspect", protocol::Encode(request), timeout_ms));
}

protocol::InspectResult Client::inspect(const protocol::ObjectSpec& object, double density,
                                        std::optional<double> timeout_ms) {
  return inspect(protocol::InspectRequest{object, density}, timeout_ms);
}

protocol::DecomposeResult Client::decompose(const protocol::DecomposeRequest& request,
                                            std::optional<double> timeout_ms) {
  return protocol::DecodeDecomposeResult(call("Decompose", protocol::Encode(request), timeout_ms));
}

protocol::CancelResult Client::cancel(const protocol::CancelRequest& request) {
  return protocol::DecodeCancelResult(call("Cancel", protocol::Encode(request)));
}

protocol::CancelResult Client::cancel(int64_t id) { return cancel(protocol::CancelRequest{id}); }

void Client::send_line(std::string_view line) { impl_->WriteLine(line); }
std::string Client::read_line() { return impl_->ReadLine(); }

}  // namespace imap
