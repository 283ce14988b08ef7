// The offered methods, one line each: IMAP_METHOD(Name, Execution).
// The handler is `nlohmann::json Handle<Name>(RequestContext&)` in server/handlers/<name>.cpp
// (namespace imap::server::handlers). Execution: kInline (cheap, never blocks: runs on the
// connection's strand) or kWorker (anything that computes: the planning pool).
// A method not listed here answers -32601 Method not found.
IMAP_METHOD(Status, kInline)
IMAP_METHOD(Cancel, kInline)
IMAP_METHOD(Inspect, kWorker)
IMAP_METHOD(Scenes, kInline)
IMAP_METHOD(LoadScene, kWorker)
IMAP_METHOD(UpdateScene, kWorker)
IMAP_METHOD(UnloadScene, kWorker)
IMAP_METHOD(GraspPlan, kWorker)
IMAP_METHOD(Decompose, kWorker)
IMAP_METHOD(PlanPath, kWorker)
IMAP_METHOD(PickPlace, kWorker)
IMAP_METHOD(HandOver, kWorker)
