// Objects handed out as shared pointers that come back to the pool when the last holder lets go,
// on whichever thread that is, so that their vectors keep their capacity: a dataflow that sends a
// fresh message per chunk allocates nothing per chunk once warm. The pool outlives every object
// it handed out (each holds a reference to it); take() gives a used object as it was returned,
// for the caller to reset.
#pragma once

#include <concurrentqueue/concurrentqueue.h>

#include <memory>

namespace evd {

template <class T>
class RecyclingPool : public std::enable_shared_from_this<RecyclingPool<T>> {
 public:
  static std::shared_ptr<RecyclingPool> make() { return std::shared_ptr<RecyclingPool>(new RecyclingPool()); }
  RecyclingPool(const RecyclingPool&) = delete;
  RecyclingPool& operator=(const RecyclingPool&) = delete;
  ~RecyclingPool() {
    T* t = nullptr;
    while (free_.try_dequeue(t)) delete t;
  }
  std::shared_ptr<T> take() {
    T* t = nullptr;
    if (!free_.try_dequeue(t)) t = new T();
    return std::shared_ptr<T>(t, [pool = this->shared_from_this()](T* done) { pool->free_.enqueue(done); });
  }

 private:
  RecyclingPool() = default;
  moodycamel::ConcurrentQueue<T*> free_;
};

}  // namespace evd
