// Intentionally no code: the child-process runner is support/process.cc
// (library valet_process). tests/server/rpc/CMakeLists.txt still lists this
// file among rpc_security_startup_test's sources; tests/CMakeLists.txt links
// that test to valet_process instead. Delete this file once that line is
// replaced by `LIBS valet_process`.
