// std::mutex and std::condition_variable as clang's thread-safety analysis
// understands them: libstdc++'s own types carry no capability attributes, so
// a GUARDED_BY naming a std::mutex would check nothing.
#ifndef VALET_COMMON_MUTEX_H_
#define VALET_COMMON_MUTEX_H_

#include <chrono>
#include <condition_variable>
#include <mutex>

#include "common/thread_annotations.h"

namespace valet {

class VALET_CAPABILITY("mutex") Mutex {
 public:
  Mutex() = default;
  Mutex(const Mutex&) = delete;
  Mutex& operator=(const Mutex&) = delete;

  void lock() VALET_ACQUIRE() { mu_.lock(); }
  void unlock() VALET_RELEASE() { mu_.unlock(); }
  bool try_lock() VALET_TRY_ACQUIRE(true) { return mu_.try_lock(); }

 private:
  std::mutex mu_;
};

// Holds `mu` from construction to destruction.
class VALET_SCOPED_CAPABILITY MutexLock {
 public:
  explicit MutexLock(Mutex& mu) VALET_ACQUIRE(mu) : mu_(mu) { mu_.lock(); }
  ~MutexLock() VALET_RELEASE() { mu_.unlock(); }
  MutexLock(const MutexLock&) = delete;
  MutexLock& operator=(const MutexLock&) = delete;

 private:
  Mutex& mu_;
};

// A condition variable waited on with a Mutex held (not a lock object), so
// the analysis sees the mutex held before and after every wait. Callers
// loop on their condition in their own body, where the analysis can check
// the fields it reads: `while (!ready_) cv_.Wait(mu_);`.
class CondVar {
 public:
  void Wait(Mutex& mu) VALET_REQUIRES(mu) { cv_.wait(mu); }
  // False once `deadline` has passed.
  bool WaitUntil(Mutex& mu, std::chrono::steady_clock::time_point deadline) VALET_REQUIRES(mu) {
    return cv_.wait_until(mu, deadline) == std::cv_status::no_timeout;
  }
  template <typename Rep, typename Period>
  bool WaitFor(Mutex& mu, std::chrono::duration<Rep, Period> timeout) VALET_REQUIRES(mu) {
    return WaitUntil(mu, std::chrono::steady_clock::now() + timeout);
  }
  void NotifyOne() { cv_.notify_one(); }
  void NotifyAll() { cv_.notify_all(); }

 private:
  std::condition_variable_any cv_;
};

}  // namespace valet

#endif  // VALET_COMMON_MUTEX_H_
