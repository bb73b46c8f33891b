#pragma once

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace obsfm {

// A worker's failure (text): the coordinator fails the run with it, and a
// worker rank that failed before serving says so with it.
inline constexpr uint8_t kWorkerFailedKind = 6;
// The kind of the message that stops a worker (the session sends it when
// it ends; the other kinds are the protocol's, cluster/protocol.h).
inline constexpr uint8_t kStopWorkerKind = 7;
// A worker's last message, once its threads have finished: the coordinator
// receives (and drops) what they still sent until every worker has said it.
inline constexpr uint8_t kWorkerStoppedKind = 8;

// One message between the coordinator (the rank that owns the workspace
// database) and a worker: a kind (cluster/protocol.h) and a body of bytes.
struct ClusterMessage {
  int worker = -1;  // the worker it came from or goes to
  uint8_t kind = 0;
  std::string body;
};

// The coordinator's side of a distributed run: workers 0..size()-1, whatever
// carries the bytes (in-process queues, MPI). Send and Receive are called
// from the coordinator's thread only.
class WorkerLinks {
 public:
  virtual ~WorkerLinks() = default;
  virtual int size() const = 0;
  virtual void Send(int worker, uint8_t kind, std::string body) = 0;
  // The next message from any worker; blocks until one comes.
  virtual ClusterMessage Receive() = 0;

  // Each worker's first message (what it offers), once the coordinator
  // has received them all.
  std::vector<std::string> hello;
};

// A worker's side: the coordinator. Thread-safe (a worker's threads send
// their results as they finish).
class CoordinatorLink {
 public:
  virtual ~CoordinatorLink() = default;
  virtual void Send(uint8_t kind, std::string body) = 0;
  // The next message from the coordinator; blocks until one comes.
  virtual ClusterMessage Receive() = 0;
};

// A blocking queue between threads of one process.
template <typename T>
class BlockingQueue {
 public:
  void Push(T item) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      items_.push_back(std::move(item));
    }
    ready_.notify_one();
  }
  T Pop() {
    std::unique_lock<std::mutex> lock(mutex_);
    ready_.wait(lock, [&] { return !items_.empty(); });
    T item = std::move(items_.front());
    items_.pop_front();
    return item;
  }
  bool TryPop(T* item) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (items_.empty()) return false;
    *item = std::move(items_.front());
    items_.pop_front();
    return true;
  }

 private:
  std::mutex mutex_;
  std::condition_variable ready_;
  std::deque<T> items_;
};
using MessageQueue = BlockingQueue<ClusterMessage>;

// Workers as threads of this process, over queues: the tests' cluster, and
// the coordinator rank's own worker in an MPI run.
class LocalCluster {
 public:
  explicit LocalCluster(int num_workers);
  ~LocalCluster();
  WorkerLinks& coordinator();
  CoordinatorLink& worker(int w);
  // The coordinator's next message if one is there (coordinator().Receive()
  // waits for it).
  bool TryReceive(ClusterMessage* message);

 private:
  class Coordinator;
  class Worker;
  std::vector<MessageQueue> to_worker_;
  MessageQueue to_coordinator_;
  std::unique_ptr<Coordinator> coordinator_;
  std::vector<std::unique_ptr<Worker>> workers_;
};

}  // namespace obsfm
