#include "gvio/pipeline/bounded_queue.hpp"

#include <gtest/gtest.h>

#include <thread>
#include <vector>

namespace gvio {
namespace {

TEST(BoundedQueue, PreservesOrderAcrossThreadsAndRespectsCapacity) {
  BoundedQueue<int> q(3);
  std::vector<int> got;
  std::thread consumer([&] {
    while (auto v = q.pop()) got.push_back(*v);
  });
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(q.push(i));
  q.close();
  consumer.join();
  ASSERT_EQ(got.size(), 1000u);
  for (int i = 0; i < 1000; ++i) EXPECT_EQ(got[i], i);
  EXPECT_LE(q.maxDepth(), 3u);
}

TEST(BoundedQueue, CloseDrainsThenFails) {
  BoundedQueue<int> q(4);
  q.push(1);
  q.push(2);
  q.close();
  EXPECT_FALSE(q.push(3));
  EXPECT_EQ(*q.pop(), 1);
  EXPECT_EQ(*q.pop(), 2);
  EXPECT_FALSE(q.pop().has_value());
}

TEST(BoundedQueue, CloseWakesABlockedProducer) {
  BoundedQueue<int> q(1);
  q.push(0);
  bool result = true;
  std::thread producer([&] { result = q.push(1); });
  q.close();
  producer.join();
  EXPECT_FALSE(result);
}

}  // namespace
}  // namespace gvio
