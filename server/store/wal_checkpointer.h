// Copies a SQLite WAL back into its database file on a thread of its own.
//
// SQLite's automatic checkpoint runs inside the commit that takes the WAL
// past 1,000 pages, on the committing thread. For the ledger that is the
// writer, so with a thousand cars one commit in ten took 10-50 ms and every
// grant queued behind it waited (issue 15). This one is told of each
// commit's WAL size by SQLite's WAL hook and runs a PASSIVE checkpoint,
// which never blocks the writer: it copies what no reader still needs and
// leaves the rest for next time. The WAL starts over from its beginning at
// the first commit after a checkpoint that copied all of it.
#ifndef VALET_SERVER_STORE_WAL_CHECKPOINTER_H_
#define VALET_SERVER_STORE_WAL_CHECKPOINTER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "common/mutex.h"
#include "common/status.h"
#include "server/store/sqlite_db.h"

namespace valet {

class WalCheckpointer {
 public:
  // Takes over `writer`'s checkpoints (its automatic checkpoint is turned
  // off), on a second connection to `path` through `vfs`. `writer`'s
  // connection must outlive this; it may move.
  static Result<std::unique_ptr<WalCheckpointer>> Start(sqlite::Db& writer,
                                                        const std::string& path,
                                                        const std::string& vfs,
                                                        int wal_pages = 1000);
  ~WalCheckpointer();  // stops the thread and gives the writer its hook back
  WalCheckpointer(const WalCheckpointer&) = delete;
  WalCheckpointer& operator=(const WalCheckpointer&) = delete;

  // The WAL can start over only once a checkpoint has copied all of it, so
  // under commits without a pause the thread never gets there: at this
  // many times `wal_pages` the writer's commit checkpoints, as SQLite's own would.
  static constexpr int kInlineFactor = 8;

 private:
  WalCheckpointer(sqlite3* writer, sqlite::Db own, int wal_pages);
  // SQLite's WAL hook, on the writer's thread after each commit.
  static int OnCommit(void* self, sqlite3* db, const char* schema, int pages);
  void Loop();

  sqlite3* const writer_;  // the connection (not the Db, which moves) whose hook this is
  sqlite::Db db_;  // touched only by thread_
  const int wal_pages_;
  Mutex mu_;
  CondVar cv_;
  bool due_ VALET_GUARDED_BY(mu_) = false;
  // From the commit that finds the WAL past the inline threshold to the
  // first commit after it started over: the thread starts no pass (OnCommit
  // says why).
  bool writer_turn_ VALET_GUARDED_BY(mu_) = false;
  bool in_pass_ VALET_GUARDED_BY(mu_) = false;  // the thread is in a checkpoint
  CondVar pass_done_;                           // the writer waits on it for in_pass_ to clear
  bool stopping_ VALET_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace valet

#endif  // VALET_SERVER_STORE_WAL_CHECKPOINTER_H_
