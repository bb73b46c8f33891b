#include "host/mpi/mpi_session.h"

#include <mpi.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <list>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace obsfm::host {
namespace {

// Polls back off from 50 us to 5 ms while nothing comes: a waiting rank
// leaves its core to the ranks that work (a blocking MPI receive spins).
class Backoff {
 public:
  void Wait() {
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us_));
    delay_us_ = std::min(delay_us_ * 2, 5000);
  }
  void Reset() { delay_us_ = 50; }

 private:
  int delay_us_ = 50;
};

void Check(int code, const char* what) {
  if (code != MPI_SUCCESS) {
    throw std::runtime_error(std::string("MPI: ") + what + " failed");
  }
}

// Sends that have not completed, with their bytes: nothing blocks on a
// send (two ranks each blocked sending to the other would wait forever).
class PendingSends {
 public:
  void Start(int dest, int tag, std::string body) {
    if (body.size() > static_cast<size_t>(INT32_MAX)) {
      throw std::runtime_error("MPI: a message over 2 GB");
    }
    sends_.push_back({MPI_REQUEST_NULL, std::move(body)});
    Send& s = sends_.back();
    Check(MPI_Isend(s.body.data(), static_cast<int>(s.body.size()), MPI_BYTE,
                    dest, tag, MPI_COMM_WORLD, &s.request),
          "Isend");
  }
  // Drops the completed ones; true when none is left.
  bool Progress() {
    for (auto it = sends_.begin(); it != sends_.end();) {
      int done = 0;
      Check(MPI_Test(&it->request, &done, MPI_STATUS_IGNORE), "Test");
      it = done ? sends_.erase(it) : std::next(it);
    }
    return sends_.empty();
  }

 private:
  struct Send {
    MPI_Request request;
    std::string body;
  };
  std::list<Send> sends_;
};

// A message from `source` (MPI_ANY_SOURCE) if one is there.
bool TryReceive(int source, ClusterMessage* m) {
  int flag = 0;
  MPI_Status status;
  Check(MPI_Iprobe(source, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &status),
        "Iprobe");
  if (!flag) return false;
  int count = 0;
  Check(MPI_Get_count(&status, MPI_BYTE, &count), "Get_count");
  m->body.resize(count);
  m->kind = static_cast<uint8_t>(status.MPI_TAG);
  m->worker = status.MPI_SOURCE;
  Check(MPI_Recv(m->body.data(), count, MPI_BYTE, status.MPI_SOURCE,
                 status.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE),
        "Recv");
  return true;
}

// Rank 0's workers: worker 0 a thread here (over queues), worker r > 0
// rank r. Called from rank 0's main thread only.
class RankZeroLinks : public WorkerLinks {
 public:
  RankZeroLinks(int size, const std::function<void(CoordinatorLink&)>& serve)
      : size_(size), local_(1) {
    thread_ = std::thread([this, serve] {
      try {
        serve(local_.worker(0));
      } catch (const std::exception&) {
        // Sent to the coordinator as an error message already.
      }
    });
  }
  int size() const override { return size_; }
  void Send(int worker, uint8_t kind, std::string body) override {
    if (worker == 0) {
      local_.coordinator().Send(0, kind, std::move(body));
    } else {
      sends_.Start(worker, kind, std::move(body));
    }
  }
  ClusterMessage Receive() override {
    Backoff backoff;
    ClusterMessage m;
    for (;;) {
      sends_.Progress();
      if (local_.TryReceive(&m) || TryReceive(MPI_ANY_SOURCE, &m)) return m;
      backoff.Wait();
    }
  }
  // Stops rank 0's own worker thread (the session stops the others).
  void StopLocal() {
    Send(0, kStopWorkerKind, "");
    thread_.join();
  }
  PendingSends& sends() { return sends_; }

 private:
  int size_;
  LocalCluster local_;
  std::thread thread_;
  PendingSends sends_;
};

// A worker rank's link to rank 0; its threads send, its main thread
// receives (MPI calls one at a time: MPI_THREAD_SERIALIZED). It remembers
// whether the stop came, and whether the failure and the last message went.
class WorkerRankLink : public CoordinatorLink {
 public:
  void Send(uint8_t kind, std::string body) override {
    std::unique_lock<std::mutex> lock(mutex_);
    failed_sent_ |= kind == kWorkerFailedKind;
    stopped_sent_ |= kind == kWorkerStoppedKind;
    sends_.Start(0, kind, std::move(body));
    // Waits with the lock released between polls: the main thread goes on
    // receiving (rank 0 may be sending to us at the same time).
    Backoff backoff;
    while (!sends_.Progress()) {
      lock.unlock();
      backoff.Wait();
      lock.lock();
    }
  }
  ClusterMessage Receive() override {
    Backoff backoff;
    ClusterMessage m;
    for (;;) {
      {
        std::lock_guard<std::mutex> lock(mutex_);
        sends_.Progress();
        if (TryReceive(0, &m)) {
          stop_received_ |= m.kind == kStopWorkerKind;
          return m;
        }
      }
      backoff.Wait();
    }
  }
  // The way out of a rank that did not serve to the end: its error, what
  // rank 0 still sends dropped until the stop, the last message.
  void End(const std::string& error) {
    if (stopped_sent_) return;
    if (!error.empty() && !failed_sent_) {
      Send(kWorkerFailedKind, error);
    }
    while (!stop_received_) Receive();
    Send(kWorkerStoppedKind, "");
  }

 private:
  std::mutex mutex_;
  PendingSends sends_;
  bool stop_received_ = false, failed_sent_ = false, stopped_sent_ = false;
};

// Rank 0 stopped by the launcher (a rank died, the job was cancelled):
// what it had committed stays in the database.
void SayStoppedAndExit(int signal) {
  static const char kMessage[] =
      "obsfm: rank 0 stopped by the MPI launcher (a rank failed or the job "
      "was cancelled); every image and pair committed is kept in the "
      "database: rerun the same command (any number of ranks) to go on\n";
  [[maybe_unused]] const ssize_t n = write(2, kMessage, sizeof(kMessage) - 1);
  _exit(128 + signal);
}

class MpiSession : public ClusterSession {
 public:
  MpiSession(int* argc, char*** argv) {
    int provided = 0;
    Check(MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided),
          "Init_thread");
    if (provided < MPI_THREAD_SERIALIZED) {
      MPI_Finalize();
      throw std::runtime_error(
          "MPI: this MPI library offers no MPI_THREAD_SERIALIZED");
    }
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
    MPI_Comm node;
    MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_,
                        MPI_INFO_NULL, &node);
    MPI_Comm_rank(node, &local_rank_);
    MPI_Comm_size(node, &local_size_);
    MPI_Comm_free(&node);
    if (rank_ == 0 && size_ > 1) {
      struct sigaction action = {};
      action.sa_handler = SayStoppedAndExit;
      sigaction(SIGTERM, &action, nullptr);
    }
  }
  ~MpiSession() override {
    try {
      if (!ended_) End("");
    } catch (const std::exception&) {
      // MPI failed; finalising is all that is left.
    }
    MPI_Finalize();
  }
  std::vector<std::string> End(const std::string& error) override {
    ended_ = true;
    if (rank_ > 0) {
      coordinator_.End(error);
      return {};
    }
    return StopWorkers(error);
  }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  int local_rank() const override { return local_rank_; }
  int local_size() const override { return local_size_; }
  WorkerLinks& Workers(
      const std::function<void(CoordinatorLink&)>& serve) override {
    if (rank_ != 0) throw std::logic_error("MPI: workers of a worker rank");
    if (!links_) links_ = std::make_unique<RankZeroLinks>(size_, serve);
    return *links_;
  }
  CoordinatorLink& Coordinator() override {
    if (rank_ == 0) throw std::logic_error("MPI: rank 0 has no coordinator");
    return coordinator_;
  }

 private:
  // Rank 0: every worker is stopped, whether rank 0 used them or failed
  // first; the failures they report on the way are returned, but for those
  // that are rank 0's own `error` again (a bad flag fails every rank).
  std::vector<std::string> StopWorkers(const std::string& error) {
    if (links_) links_->StopLocal();
    PendingSends stops;
    for (int r = 1; r < size_; ++r) stops.Start(r, kStopWorkerKind, "");
    // What workers still send (results of a failed run's work in flight)
    // is received and dropped until each has said it stopped: a large send
    // is never left waiting for a receive that will not come.
    std::vector<std::string> failures;
    int stopped = 0;
    Backoff backoff;
    ClusterMessage m;
    while (stopped < size_ - 1 || !stops.Progress() ||
           (links_ && !links_->sends().Progress())) {
      if (!TryReceive(MPI_ANY_SOURCE, &m)) {
        backoff.Wait();
        continue;
      }
      backoff.Reset();
      stopped += m.kind == kWorkerStoppedKind;
      if (m.kind == kWorkerFailedKind && m.body != error) {
        failures.push_back("rank " + std::to_string(m.worker) + ": " + m.body);
      }
    }
    return failures;
  }

  int rank_ = 0, size_ = 1, local_rank_ = 0, local_size_ = 1;
  bool ended_ = false;
  std::unique_ptr<RankZeroLinks> links_;
  WorkerRankLink coordinator_;
};

}  // namespace

std::unique_ptr<ClusterSession> StartMpiSession(int* argc, char*** argv) {
  if (LaunchedWorldSize() == 0) return nullptr;
  return std::make_unique<MpiSession>(argc, argv);
}

}  // namespace obsfm::host
