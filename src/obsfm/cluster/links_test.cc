#include "obsfm/cluster/links.h"

#include <gtest/gtest.h>

#include <thread>

#include "obsfm/cluster/byte_stream.h"

namespace obsfm {
namespace {

TEST(LocalCluster, MessagesReachTheirWorkerAndComeBackTagged) {
  LocalCluster cluster(3);
  std::vector<std::thread> workers;
  for (int w = 0; w < 3; ++w) {
    workers.emplace_back([&cluster, w] {
      CoordinatorLink& link = cluster.worker(w);
      for (;;) {
        const ClusterMessage m = link.Receive();
        if (m.kind == 0) return;
        link.Send(m.kind + 1, m.body + std::to_string(w));
      }
    });
  }
  WorkerLinks& links = cluster.coordinator();
  EXPECT_EQ(links.size(), 3);
  for (int w = 0; w < 3; ++w) links.Send(w, 5, "to ");
  std::vector<std::string> replies(3);
  for (int i = 0; i < 3; ++i) {
    const ClusterMessage m = links.Receive();
    EXPECT_EQ(m.kind, 6);
    replies.at(m.worker) = m.body;
  }
  EXPECT_EQ(replies, (std::vector<std::string>{"to 0", "to 1", "to 2"}));
  for (int w = 0; w < 3; ++w) links.Send(w, 0, "");
  for (std::thread& t : workers) t.join();
  EXPECT_THROW(LocalCluster(0), std::invalid_argument);
}

TEST(ByteStream, ValuesStringsAndVectorsRoundTrip) {
  ByteWriter w;
  w.Put<int32_t>(-7);
  w.PutString("name");
  w.PutVector(std::vector<double>{1.5, 2.5});
  w.Put<uint8_t>(1);
  const std::string bytes = w.Take();
  ByteReader r(bytes);
  EXPECT_EQ(r.Get<int32_t>(), -7);
  EXPECT_EQ(r.GetString(), "name");
  EXPECT_EQ(r.GetVector<double>(), (std::vector<double>{1.5, 2.5}));
  EXPECT_EQ(r.Get<uint8_t>(), 1);
  EXPECT_TRUE(r.AtEnd());
  EXPECT_THROW(r.Get<uint8_t>(), std::runtime_error);
}

TEST(ByteStream, LengthsPastTheEndAreErrorsNotReads) {
  ByteWriter w;
  w.Put<uint64_t>(uint64_t{1} << 60);  // a vector "that long"
  const std::string bytes = w.Take();
  ByteReader strings(bytes), vectors(bytes);
  EXPECT_THROW(strings.GetString(), std::runtime_error);
  EXPECT_THROW(vectors.GetVector<double>(), std::runtime_error);
}

}  // namespace
}  // namespace obsfm
