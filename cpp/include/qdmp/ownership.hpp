// One owner at a time: an object with internal state (a DMP, a kinematic
// chain) is used by one thread at a time. A second thread that calls into it
// while a call is in progress gets ConcurrentUse instead of a silent race; the
// owning thread may nest calls (a control loop holds its DMP for the whole
// run and steps it inside).
#pragma once

#include <atomic>
#include <stdexcept>
#include <string>
#include <thread>

namespace qdmp {

// Thrown in the second thread; Python: RuntimeError.
class ConcurrentUse : public std::runtime_error {
 public:
  explicit ConcurrentUse(const std::string& what)
      : std::runtime_error(what + " is in use by another thread (a qdmp object has one owner at a time)") {}
};

// The owner of an object: copies start without one.
class Owner {
 public:
  Owner() = default;
  Owner(const Owner&) {}
  Owner& operator=(const Owner&) { return *this; }

  // Takes the object for the calling thread (nested calls of the owner pass).
  void acquire(const char* what) {
    const std::thread::id me = std::this_thread::get_id();
    std::thread::id none;
    if (thread_.compare_exchange_strong(none, me, std::memory_order_acquire)) {
      depth_ = 1;
      return;
    }
    if (none == me) {
      ++depth_;
      return;
    }
    throw ConcurrentUse(what);
  }
  void release() {
    if (--depth_ == 0) thread_.store(std::thread::id(), std::memory_order_release);
  }

 private:
  std::atomic<std::thread::id> thread_{};
  int depth_ = 0;  // touched by the owning thread only
};

// The object taken for the scope of a call.
class Hold {
 public:
  Hold(Owner& owner, const char* what) : owner_(owner) { owner_.acquire(what); }
  ~Hold() { owner_.release(); }
  Hold(const Hold&) = delete;
  Hold& operator=(const Hold&) = delete;

 private:
  Owner& owner_;
};

}  // namespace qdmp
