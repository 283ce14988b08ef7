// A minimal program using the installed client library (find_package(imap)):
// prints the server's status and inspects a procedural mug.
//   imap_demo [HOST [PORT]]
#include <iostream>

#include "clients/client.h"

int main(int argc, char** argv) {
  imap::ClientOptions options;
  if (argc > 1) options.host = argv[1];
  if (argc > 2) options.port = static_cast<uint16_t>(std::stoi(argv[2]));
  try {
    imap::Client client(options);
    const imap::protocol::StatusResult status = client.status();
    std::cout << "connected to imapd " << status.version << " (" << status.protocol << "), " << status.workers
              << " workers\n";
    imap::protocol::ObjectSpec mug;
    mug.kind = imap::protocol::ObjectSpec::Kind::kShape;
    mug.shape = "mug";
    const imap::protocol::InspectResult report = client.inspect(mug);
    std::cout << "mug: " << report.triangles << " triangles, closed " << report.closed << ", genus "
              << (report.genus ? std::to_string(*report.genus) : "-") << ", volume "
              << (report.volume ? *report.volume : 0.0) << " m^3\n";
    return 0;
  } catch (const imap::RpcError& e) {
    std::cerr << "imap_demo: server error " << e.code() << ": " << e.what() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "imap_demo: " << e.what() << "\n";
    return 1;
  }
}
