#include "obsfm/util/work_queue.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>

namespace obsfm {
namespace {

TEST(WorkQueue, CommitsEveryItemOnceUnderTheLock) {
  for (const int threads : {1, 2, 7}) {
    WorkQueue queue(threads);
    std::multiset<size_t> committed;
    int inside = 0, most_inside = 0;
    queue.Run<size_t>(
        100, [](size_t k) { return k * k; },
        [&](size_t k, size_t& square) {
          most_inside = std::max(most_inside, ++inside);
          EXPECT_EQ(square, k * k);
          committed.insert(k);
          --inside;
        });
    EXPECT_EQ(committed.size(), 100u);
    EXPECT_EQ(std::set<size_t>(committed.begin(), committed.end()).size(),
              100u);
    EXPECT_EQ(most_inside, 1);  // commits never overlap
  }
  WorkQueue empty(4);
  empty.Run<int>(
      0, [](size_t) { return 0; }, [](size_t, int&) { FAIL() << "no items"; });
}

TEST(WorkQueue, AFailureStopsTheQueueKeepsWhatWasDoneAndIsRethrown) {
  WorkQueue queue(1);  // one worker: items in order
  std::vector<size_t> committed;
  EXPECT_THROW(queue.Run<size_t>(
                   10,
                   [](size_t k) -> size_t {
                     if (k == 4) throw std::runtime_error("item 4 is bad");
                     return k;
                   },
                   [&](size_t k, size_t&) { committed.push_back(k); }),
               std::runtime_error);
  EXPECT_EQ(committed, (std::vector<size_t>{0, 1, 2, 3}));
}

}  // namespace
}  // namespace obsfm
