// Objects handed out as shared pointers that come back to the pool when the last holder lets go,
// on whichever thread that is, so that their vectors keep their capacity: a dataflow that sends a
// fresh message per chunk allocates nothing per chunk once warm. The shared pointers' control
// blocks are recycled too (a block per object in use, at most). The pool outlives every object
// it handed out (each holds a reference to it); take() gives a used object as it was returned,
// for the caller to reset.
#pragma once

#include <concurrentqueue/concurrentqueue.h>

#include <cstddef>
#include <memory>
#include <new>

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
    return std::shared_ptr<T>(t, [pool = this->shared_from_this()](T* done) { pool->free_.enqueue(done); }, BlockAllocator<T>(blocks_));
  }

 private:
  // Raw memory for the control blocks, which are all of one type and so of one size. Kept apart
  // from the pool: a block is given back after its deleter, which may hold the pool's last reference.
  struct Blocks {
    moodycamel::ConcurrentQueue<void*> free;
    ~Blocks() {
      void* p = nullptr;
      while (free.try_dequeue(p)) ::operator delete(p);
    }
  };
  template <class U>
  struct BlockAllocator {
    using value_type = U;
    std::shared_ptr<Blocks> blocks;
    explicit BlockAllocator(std::shared_ptr<Blocks> b) : blocks(std::move(b)) {}
    template <class V>
    BlockAllocator(const BlockAllocator<V>& other) : blocks(other.blocks) {}
    U* allocate(std::size_t n) {
      void* p = nullptr;
      if (n != 1 || !blocks->free.try_dequeue(p)) p = ::operator new(n * sizeof(U));
      return static_cast<U*>(p);
    }
    void deallocate(U* p, std::size_t n) {
      if (n == 1) blocks->free.enqueue(p);
      else ::operator delete(p);
    }
    template <class V>
    bool operator==(const BlockAllocator<V>& other) const { return blocks == other.blocks; }
  };

  RecyclingPool() = default;
  moodycamel::ConcurrentQueue<T*> free_;
  std::shared_ptr<Blocks> blocks_ = std::make_shared<Blocks>();
};

}  // namespace evd
