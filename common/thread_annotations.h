// Clang's thread-safety attributes (-Wthread-safety), spelled once. They
// turn the "guarded by mu_" comments into facts the compiler checks:
// scripts/thread-safety compiles Valet with clang and fails on a field read
// or written without its mutex held. With GCC they expand to nothing.
#ifndef VALET_COMMON_THREAD_ANNOTATIONS_H_
#define VALET_COMMON_THREAD_ANNOTATIONS_H_

#if defined(__clang__)
#define VALET_THREAD_ATTRIBUTE(x) __attribute__((x))
#else
#define VALET_THREAD_ATTRIBUTE(x)
#endif

// A type that is a lock (Mutex).
#define VALET_CAPABILITY(name) VALET_THREAD_ATTRIBUTE(capability(name))
// A RAII type that holds a lock for its lifetime (MutexLock).
#define VALET_SCOPED_CAPABILITY VALET_THREAD_ATTRIBUTE(scoped_lockable)
// A field read or written only with `mu` held.
#define VALET_GUARDED_BY(mu) VALET_THREAD_ATTRIBUTE(guarded_by(mu))
// A pointer whose pointee is touched only with `mu` held.
#define VALET_PT_GUARDED_BY(mu) VALET_THREAD_ATTRIBUTE(pt_guarded_by(mu))
// A function the caller must call with `...` held.
#define VALET_REQUIRES(...) VALET_THREAD_ATTRIBUTE(requires_capability(__VA_ARGS__))
// A function that must not be called with `...` held (it takes them).
#define VALET_EXCLUDES(...) VALET_THREAD_ATTRIBUTE(locks_excluded(__VA_ARGS__))
#define VALET_ACQUIRE(...) VALET_THREAD_ATTRIBUTE(acquire_capability(__VA_ARGS__))
#define VALET_RELEASE(...) VALET_THREAD_ATTRIBUTE(release_capability(__VA_ARGS__))
#define VALET_TRY_ACQUIRE(...) VALET_THREAD_ATTRIBUTE(try_acquire_capability(__VA_ARGS__))
// Opts one function out, with a comment saying why the analysis cannot see it.
#define VALET_NO_THREAD_SAFETY_ANALYSIS VALET_THREAD_ATTRIBUTE(no_thread_safety_analysis)

#endif  // VALET_COMMON_THREAD_ANNOTATIONS_H_
