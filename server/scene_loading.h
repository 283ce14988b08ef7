#pragma once
/// @file
/// Loading the scene at start-up (--scene, else the bundled default scene).

namespace imap::server {

class ServerState;

/// Loads the configured scene into `state`. While no scene loader (core/scene) is part of
/// the build, it logs that the server runs with an empty scene; an explicit --scene is then
/// an error (std::runtime_error), never silently ignored.
void LoadStartupScene(ServerState& state);

}  // namespace imap::server
