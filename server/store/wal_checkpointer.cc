#include "server/store/wal_checkpointer.h"

#include <spdlog/spdlog.h>
#include <sqlite3.h>

namespace valet {

Result<std::unique_ptr<WalCheckpointer>> WalCheckpointer::Start(sqlite::Db& writer,
                                                                const std::string& path,
                                                                const std::string& vfs,
                                                                int wal_pages) {
  VALET_ASSIGN_OR_RETURN(auto own, sqlite::Db::Open(path, /*busy_timeout_ms=*/0,
                                                    /*read_only=*/false, vfs));
  // A connection learns that the database is in WAL mode on its first
  // read; until then a checkpoint on it does nothing.
  VALET_RETURN_IF_ERROR(own.Exec("PRAGMA journal_mode"));
  auto checkpointer = std::unique_ptr<WalCheckpointer>(
      new WalCheckpointer(writer.raw(), std::move(own), wal_pages));
  // Replaces the automatic checkpoint, which is itself a WAL hook.
  sqlite3_wal_hook(writer.raw(), &WalCheckpointer::OnCommit, checkpointer.get());
  return checkpointer;
}

WalCheckpointer::WalCheckpointer(sqlite3* writer, sqlite::Db own, int wal_pages)
    : writer_(writer), db_(std::move(own)), wal_pages_(wal_pages) {
  thread_ = std::thread([this] { Loop(); });
}

WalCheckpointer::~WalCheckpointer() {
  sqlite3_wal_autocheckpoint(writer_, wal_pages_);  // also drops our hook
  {
    MutexLock lock(mu_);
    stopping_ = true;
  }
  cv_.NotifyOne();
  thread_.join();
}

int WalCheckpointer::OnCommit(void* self, sqlite3* db, const char* schema, int pages) {
  auto* c = static_cast<WalCheckpointer*>(self);
  const int inline_pages = kInlineFactor * c->wal_pages_;
  if (pages >= inline_pages) {
    // The writer never paused long enough for the thread to copy all of the
    // WAL, which must happen before it can start over: copy it here, as
    // SQLite would, where no commit can append meanwhile. Under load the
    // thread's passes hold SQLite's checkpoint lock back to back, and a
    // checkpoint that finds it taken is BUSY at once: commit after commit
    // failed so, and the WAL grew without bound. So the thread stands aside
    // until the WAL has started over, and the writer waits out a pass under
    // way, as long as SQLite's own inline checkpoint would have taken.
    {
      MutexLock lock(c->mu_);
      c->writer_turn_ = true;
      while (c->in_pass_) c->pass_done_.Wait(c->mu_);
    }
    (void)sqlite3_wal_checkpoint_v2(db, schema, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
    return SQLITE_OK;
  }
  bool wake = false;
  {
    MutexLock lock(c->mu_);
    if (c->writer_turn_) {
      c->writer_turn_ = false;  // the WAL started over: the thread's turn again
      wake = true;
    }
    if (pages >= c->wal_pages_) {
      wake = wake || !c->due_;
      c->due_ = true;
    }
  }
  if (wake) c->cv_.NotifyOne();
  return SQLITE_OK;
}

void WalCheckpointer::Loop() {
  bool behind = false;  // the last pass left frames the writer appended meanwhile
  while (true) {
    {
      MutexLock lock(mu_);
      while (!stopping_ && (writer_turn_ || (!due_ && !behind))) cv_.Wait(mu_);
      if (stopping_) return;
      due_ = false;
      in_pass_ = true;
    }
    int wal_frames = 0;
    int copied = 0;
    const int rc = sqlite3_wal_checkpoint_v2(db_.raw(), nullptr, SQLITE_CHECKPOINT_PASSIVE,
                                             &wal_frames, &copied);
    // Each pass copies only frames not copied yet, so going again at once
    // is no spin: it is the work of the frames appended during this one.
    {
      MutexLock lock(mu_);
      in_pass_ = false;
    }
    pass_done_.NotifyOne();
    behind = rc == SQLITE_OK && copied < wal_frames;
    // BUSY: another connection is checkpointing; the next commit asks again.
    if (rc != SQLITE_OK && rc != SQLITE_BUSY) {
      spdlog::warn("event=wal_checkpoint_failed db={} why=\"{}\"", db_.path(),
                   sqlite3_errmsg(db_.raw()));
    }
  }
}

}  // namespace valet
