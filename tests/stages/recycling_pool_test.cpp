// The recycling pool (stages/recycling_pool.hpp): an object comes back when its last holder lets
// go, on any thread, and is handed out again as it was; the pool lives while any object does.
#include <gtest/gtest.h>

#include <thread>
#include <vector>

#include "stages/recycling_pool.hpp"

namespace evd {
namespace {

TEST(RecyclingPool, AnObjectComesBackWhenItsLastHolderLetsGoAndIsHandedOutAgain) {
  auto pool = RecyclingPool<std::vector<int>>::make();
  std::shared_ptr<std::vector<int>> a = pool->take();
  a->assign(1000, 7);
  const std::vector<int>* first = a.get();
  auto copy = a;
  a.reset();
  auto b = pool->take();  // `copy` still holds the first: a new one
  EXPECT_NE(b.get(), first);
  EXPECT_TRUE(b->empty());
  copy.reset();
  auto again = pool->take();
  EXPECT_EQ(again.get(), first);
  EXPECT_EQ(again->size(), 1000u);  // as it was returned: the caller resets it
  EXPECT_GE(again->capacity(), 1000u);
}

TEST(RecyclingPool, ObjectsReturnedOnOtherThreadsOutliveThePoolsOwner) {
  auto pool = RecyclingPool<std::vector<int>>::make();
  std::vector<std::shared_ptr<std::vector<int>>> taken;
  for (int i = 0; i < 64; ++i) taken.push_back(pool->take());
  const std::weak_ptr<RecyclingPool<std::vector<int>>> watch = pool;
  pool.reset();
  EXPECT_FALSE(watch.expired()) << "the objects keep the pool alive";
  std::thread other([held = std::move(taken)]() mutable {
    for (auto& t : held) t->push_back(1);
    held.clear();  // every object back, then the pool goes with the last
  });
  other.join();
  EXPECT_TRUE(watch.expired());
}

}  // namespace
}  // namespace evd
