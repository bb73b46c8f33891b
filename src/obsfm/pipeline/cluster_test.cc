// The distributed extract and match over in-process workers (the MPI run's
// protocol without MPI): the same database contents as one process.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "obsfm/cluster/byte_stream.h"
#include "obsfm/cluster/coordinator.h"
#include "obsfm/cluster/protocol.h"
#include "obsfm/cluster/worker.h"
#include "obsfm/pipeline/cluster_setup.h"
#include "obsfm/pipeline/extract_stage.h"
#include "obsfm/pipeline/match_stage.h"
#include "obsfm/testing/database_contents.h"
#include "obsfm/testing/synthetic_descriptors.h"
#include "obsfm/testing/test_dir.h"

namespace fs = std::filesystem;

namespace obsfm {
namespace {

const std::string kImages =
    std::string(OBSFM_TEST_DATA_DIR) + "/brighton_beach/images";

// Images at half size: the sanitized build runs these tests too.
SiftExtractionOptions SmallSift() {
  SiftExtractionOptions sift;
  sift.max_image_size = 320;
  return sift;
}

// N workers as threads over a LocalCluster, stopped at the end.
class ThreadWorkers {
 public:
  explicit ThreadWorkers(int n, int threads = 1) : cluster_(n) {
    ExtractionOptions extraction;
    extraction.sift = SmallSift();
    const WorkerSetup setup = ClusterWorkerSetup({}, extraction, {}, threads);
    for (int w = 0; w < n; ++w) {
      threads_.emplace_back(
          [this, w, setup] { ServeCoordinator(cluster_.worker(w), setup); });
    }
  }
  ~ThreadWorkers() {
    for (int w = 0; w < static_cast<int>(threads_.size()); ++w) {
      cluster_.coordinator().Send(w, static_cast<uint8_t>(ClusterKind::kStop),
                                  "");
    }
    for (std::thread& t : threads_) t.join();
  }
  WorkerLinks* links() { return &cluster_.coordinator(); }

 private:
  LocalCluster cluster_;
  std::vector<std::thread> threads_;
};

class ClusterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "images");
    for (const char* name : {"DJI_0018.JPG", "DJI_0019.JPG", "DJI_0020.JPG",
                             "DJI_0021.JPG", "DJI_0030.JPG", "DJI_0031.JPG"}) {
      fs::copy(kImages + "/" + name, dir_ / "images" / name);
    }
    // One unreadable image: skipped by every worker as by one process.
    std::ofstream(dir_ / "images" / "broken.jpg") << "not a jpeg";
    input_.image_folder = (dir_ / "images").string();
  }
  // Every pair of the database's images.
  static std::vector<std::pair<int64_t, int64_t>> AllPairs(Database& db) {
    std::vector<std::pair<int64_t, int64_t>> pairs;
    const std::vector<DbImage> images = db.ReadImages();
    for (size_t i = 0; i < images.size(); ++i) {
      for (size_t j = i + 1; j < images.size(); ++j) {
        if (db.HasKeypoints(images[i].image_id) &&
            db.HasKeypoints(images[j].image_id)) {
          pairs.emplace_back(images[i].image_id, images[j].image_id);
        }
      }
    }
    return pairs;
  }
  // Extract and match in one process, or on `workers` threads.
  std::string Run(const std::string& name, int workers, int threads = 1,
                  int batch_pairs = 8) {
    const std::string path = (dir_ / name).string();
    std::unique_ptr<ThreadWorkers> pool;
    ExtractionOptions extraction;
    extraction.sift = SmallSift();
    MatchStageOptions matching;
    matching.cluster_batch_pairs = batch_pairs;
    if (workers > 0) {
      pool = std::make_unique<ThreadWorkers>(workers, threads);
      extraction.workers = matching.workers = pool->links();
    }
    const ExtractionSummary e = ExtractFeatures(input_, path, extraction);
    EXPECT_EQ(e.images_extracted, 6u) << name;
    EXPECT_EQ(e.skipped.size(), 1u) << name;
    EXPECT_EQ(e.cluster.workers, workers) << name;
    Database db = Database::Open(path);
    const MatchSummary m = MatchPairList(db, AllPairs(db), matching);
    EXPECT_EQ(m.pairs_matched, 15u) << name;
    EXPECT_EQ(m.cluster.workers, workers);
    if (workers > 0) {
      // Each image's features go to a worker at most once per worker.
      EXPECT_GE(m.cluster.images_sent, 6u);
      EXPECT_LE(m.cluster.images_sent, 6u * workers);
      EXPECT_GT(m.cluster.bytes_received, 0u);
    }
    return path;
  }
  ScopedTestDir dir_;
  PriorsInput input_;
};

TEST_F(ClusterTest, WorkersGiveTheDatabaseOfOneProcess) {
  const std::string one = Run("one.db", 0);
  EXPECT_EQ(DatabaseDifference(one, Run("two.db", 2)), "");
  EXPECT_EQ(DatabaseDifference(one, Run("three.db", 3)), "");
}

TEST_F(ClusterTest, ADistributedRunResumesAnInterruptedOne) {
  const std::string one = Run("one.db", 0);
  // Half the pairs matched in one process, the rest by two workers.
  const std::string path = (dir_ / "resumed.db").string();
  ExtractionOptions extraction;
  extraction.sift = SmallSift();
  ExtractFeatures(input_, path, extraction);
  Database db = Database::Open(path);
  auto pairs = AllPairs(db);
  MatchPairList(db, {pairs.begin(), pairs.begin() + 7}, {});
  EXPECT_EQ(DatabaseDifference(one, path), "matches: 15 rows against 7");
  ThreadWorkers pool(2);
  MatchStageOptions matching;
  matching.workers = pool.links();
  const MatchSummary m = MatchPairList(db, pairs, matching);
  EXPECT_EQ(m.pairs_already_done, 7u);
  EXPECT_EQ(m.pairs_matched, 8u);
  EXPECT_EQ(DatabaseDifference(one, path), "");
}

TEST_F(ClusterTest, AWorkersErrorFailsTheStage) {
  // A "worker" that answers hello, then fails.
  LocalCluster cluster(1);
  std::thread worker([&] {
    CoordinatorLink& link = cluster.worker(0);
    link.Send(static_cast<uint8_t>(ClusterKind::kHello), Encode(WorkerHello{}));
    link.Receive();
    link.Send(static_cast<uint8_t>(ClusterKind::kError), "disk on fire");
  });
  ExtractionOptions extraction;
  extraction.workers = &cluster.coordinator();
  try {
    ExtractFeatures(input_, (dir_ / "failed.db").string(), extraction);
    ADD_FAILURE() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "cluster worker 0: disk on fire");
  }
  worker.join();
}

TEST(ClusterWorker, AnImageItCannotOpenIsAnErrorNotASkippedImage) {
  // The coordinator listed the file: a worker that cannot open it sees
  // another file system, and the image must not be recorded as bad.
  LocalCluster cluster(1);
  WorkerSetup setup;
  bool threw = false;
  std::thread worker([&] {
    try {
      ServeCoordinator(cluster.worker(0), setup);
    } catch (const std::runtime_error&) {
      threw = true;
    }
  });
  WorkerLinks& links = cluster.coordinator();
  GreetWorkers(links);
  ExtractTask task;
  task.path = "/nonexistent-obsfm-folder/DJI_0001.JPG";
  links.Send(0, static_cast<uint8_t>(ClusterKind::kExtract), Encode(task));
  const ClusterMessage m = links.Receive();
  EXPECT_EQ(m.kind, static_cast<uint8_t>(ClusterKind::kError));
  EXPECT_NE(m.body.find("cannot open /nonexistent-obsfm-folder/DJI_0001.JPG"),
            std::string::npos)
      << m.body;
  links.Send(0, static_cast<uint8_t>(ClusterKind::kStop), "");
  worker.join();
  EXPECT_TRUE(threw);
}

// Random features of an image of `n` keypoints.
std::shared_ptr<const ImageFeatures> RandomFeatures(int n, unsigned seed) {
  std::mt19937 rng(seed);
  FeatureKeypoints keypoints;
  FeatureDescriptors descriptors(n, 128);
  for (int i = 0; i < n; ++i) {
    keypoints.push_back({float(rng() % 640), float(rng() % 480)});
    QuantiseDescriptor(RandomRootSift(rng), i, &descriptors);
  }
  CameraIntrinsics camera;
  camera.width = 640;
  camera.height = 480;
  camera.focal_px = 500;
  camera.cx = 320;
  camera.cy = 240;
  return MakeImageFeatures(std::move(keypoints), std::move(descriptors), camera,
                           true, std::nullopt);
}

TEST(ClusterWorker, AnImageStaysUntilEveryBatchUpToItsLastHasFinished) {
  // Batch 0 needs image 1 only after a slow pair (3-4); batch 1, quick,
  // needs it last and finishes first on the worker's other thread: image 1
  // must still be there for batch 0.
  LocalCluster cluster(1);
  WorkerSetup setup;
  setup.num_threads = 2;
  std::thread worker([&] { ServeCoordinator(cluster.worker(0), setup); });
  WorkerLinks& links = cluster.coordinator();
  EXPECT_EQ(GreetWorkers(links).at(0).threads, 2);
  MatchBatch first, second;
  first.index = 0;
  first.new_images = {{1, RandomFeatures(20, 1)},
                      {2, RandomFeatures(20, 2)},
                      {3, RandomFeatures(6000, 3)},
                      {4, RandomFeatures(6000, 4)}};
  first.pairs = {{3, 4}, {1, 2}};
  second.index = 1;
  second.pairs = {{1, 2}};
  second.release = {1, 2, 3, 4};
  links.Send(0, static_cast<uint8_t>(ClusterKind::kMatch), Encode(first));
  links.Send(0, static_cast<uint8_t>(ClusterKind::kMatch), Encode(second));
  std::vector<uint64_t> order;
  for (int i = 0; i < 2; ++i) {
    const ClusterMessage m = links.Receive();
    ASSERT_EQ(m.kind, static_cast<uint8_t>(ClusterKind::kMatched)) << m.body;
    order.push_back(DecodeMatchedBatch(m.body).index);
  }
  EXPECT_EQ(order, (std::vector<uint64_t>{1, 0}));  // the case in question
  links.Send(0, static_cast<uint8_t>(ClusterKind::kStop), "");
  worker.join();
}

TEST(ClusterProtocol, MessagesRoundTripAndTruncationIsAnError) {
  MatchBatch batch;
  batch.index = 7;
  FeatureDescriptors d(2, 128);
  d.setConstant(9);
  CameraPose pose;
  pose.center = {1, 2, 3};
  CameraIntrinsics camera;
  camera.width = 640;
  camera.focal_px = 500;
  batch.new_images.emplace_back(
      3, MakeImageFeatures({FeatureKeypoint{1, 2}, FeatureKeypoint{3, 4}}, d,
                           camera, true, pose));
  batch.release = {3};
  batch.pairs = {{3, 4}};
  const std::string bytes = Encode(batch);
  const MatchBatch back = DecodeMatchBatch(bytes);
  EXPECT_EQ(back.index, 7u);
  ASSERT_EQ(back.new_images.size(), 1u);
  const ImageFeatures& f = *back.new_images[0].second;
  EXPECT_EQ(f.keypoints.size(), 2u);
  EXPECT_EQ(f.keypoints[1].x, 3);
  EXPECT_EQ(f.descriptors, d);
  EXPECT_EQ(f.camera.focal_px, 500);
  ASSERT_TRUE(f.prior.has_value());
  EXPECT_EQ(f.prior->center, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(f.normalized.size(), 2u);  // recomputed from the prior
  EXPECT_EQ(back.release, std::vector<int64_t>{3});
  EXPECT_EQ(back.pairs, batch.pairs);
  for (const size_t cut : {size_t{0}, size_t{5}, bytes.size() - 1}) {
    EXPECT_THROW(DecodeMatchBatch(bytes.substr(0, cut)), std::runtime_error)
        << cut;
  }
  EXPECT_THROW(DecodeMatchBatch(bytes + "x"), std::runtime_error);
}

}  // namespace
}  // namespace obsfm
