#include "obsfm/cluster/links.h"

#include <stdexcept>

namespace obsfm {

class LocalCluster::Coordinator : public WorkerLinks {
 public:
  explicit Coordinator(LocalCluster& cluster) : cluster_(cluster) {}
  int size() const override {
    return static_cast<int>(cluster_.to_worker_.size());
  }
  void Send(int worker, uint8_t kind, std::string body) override {
    cluster_.to_worker_.at(worker).Push({worker, kind, std::move(body)});
  }
  ClusterMessage Receive() override { return cluster_.to_coordinator_.Pop(); }

 private:
  LocalCluster& cluster_;
};

class LocalCluster::Worker : public CoordinatorLink {
 public:
  Worker(LocalCluster& cluster, int w) : cluster_(cluster), w_(w) {}
  void Send(uint8_t kind, std::string body) override {
    cluster_.to_coordinator_.Push({w_, kind, std::move(body)});
  }
  ClusterMessage Receive() override { return cluster_.to_worker_[w_].Pop(); }

 private:
  LocalCluster& cluster_;
  int w_;
};

LocalCluster::LocalCluster(int num_workers)
    : to_worker_(num_workers), coordinator_(new Coordinator(*this)) {
  if (num_workers < 1) {
    throw std::invalid_argument("a cluster needs at least one worker");
  }
  for (int w = 0; w < num_workers; ++w) {
    workers_.push_back(std::make_unique<Worker>(*this, w));
  }
}

LocalCluster::~LocalCluster() = default;

WorkerLinks& LocalCluster::coordinator() { return *coordinator_; }

CoordinatorLink& LocalCluster::worker(int w) { return *workers_.at(w); }

bool LocalCluster::TryReceive(ClusterMessage* message) {
  return to_coordinator_.TryPop(message);
}

}  // namespace obsfm
