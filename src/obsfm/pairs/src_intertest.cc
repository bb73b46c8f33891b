#include "obsfm/pairs/src_intertest.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>
#include <mutex>
#include <nanoflann.hpp>
#include <optional>
#include <stdexcept>

#include "obsfm/util/threading.h"

namespace obsfm {
namespace {

struct CenterCloud {
  const std::vector<FootprintInput>* images;
  size_t kdtree_get_point_count() const { return images->size(); }
  double kdtree_get_pt(size_t i, size_t dim) const {
    return (*images)[i].center[dim];
  }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<double, CenterCloud>, CenterCloud, 2,
    uint32_t>;

// The SOC frame of an image: unit x axis along its image right on the ground.
Eigen::Vector2d SocAxis(const FootprintInput& image) {
  return image.image_right.norm() > 1e-9
             ? Eigen::Vector2d(image.image_right.normalized())
             : Eigen::Vector2d(1, 0);
}

// Width and height of the envelope of points in the frame whose x axis is
// `axis` (unit).
Eigen::Vector2d EnvelopeIn(const Eigen::Vector2d* points, int count,
                           const Eigen::Vector2d& axis) {
  double min_u = 1e300, max_u = -1e300, min_v = 1e300, max_v = -1e300;
  for (int k = 0; k < count; ++k) {
    const Eigen::Vector2d& p = points[k];
    const double u = p.dot(axis), v = axis.x() * p.y() - axis.y() * p.x();
    min_u = std::min(min_u, u);
    max_u = std::max(max_u, u);
    min_v = std::min(min_v, v);
    max_v = std::max(max_v, v);
  }
  return {max_u - min_u, max_v - min_v};
}

int Quadrant(const Eigen::Vector2d& d) {
  if (d.y() >= 0) return d.x() >= 0 ? 0 : 1;
  return d.x() < 0 ? 2 : 3;
}

// What every test of an image needs, computed once per image.
struct ImageFrame {
  Eigen::Vector2d axis;      // SOC frame x axis
  Eigen::Vector2d envelope;  // footprint width/height in that frame
  Eigen::Vector3d ray;       // unit ray from the camera to the footprint centre
};

ImageFrame MakeFrame(const FootprintInput& image) {
  ImageFrame f;
  f.axis = SocAxis(image);
  f.envelope =
      EnvelopeIn(image.polygon.vertices.data(),
                 static_cast<int>(image.polygon.vertices.size()), f.axis);
  f.ray = Eigen::Vector3d(image.center.x() - image.camera_center.x(),
                          image.center.y() - image.camera_center.y(),
                          image.ground_z - image.camera_center.z())
              .normalized();
  return f;
}

// The test of images i and j, with their per-image frames.
CandidatePair Evaluate(uint32_t i, const FootprintInput& image_i,
                       const ImageFrame& frame_i, uint32_t j,
                       const FootprintInput& image_j, const ImageFrame& frame_j,
                       double ratio) {
  const bool swap = j < i;
  CandidatePair pair;
  pair.i = swap ? j : i;
  pair.j = swap ? i : j;
  const FootprintInput& a = swap ? image_j : image_i;
  const FootprintInput& b = swap ? image_i : image_j;
  const ImageFrame& fa = swap ? frame_j : frame_i;
  const ImageFrame& fb = swap ? frame_i : frame_j;
  if (!a.valid || !b.valid) return pair;
  Eigen::Vector2d overlap[kMaxClipVertices];
  const int count = ClipConvex(a.polygon, b.polygon, overlap);
  if (count == 0) return pair;
  double twice_area = 0.0;
  for (int k = 0, prev = count - 1; k < count; prev = k++) {
    twice_area +=
        overlap[prev].x() * overlap[k].y() - overlap[k].x() * overlap[prev].y();
  }
  pair.area = static_cast<float>(0.5 * twice_area);
  // Intersection angle: between the rays from each projection centre to its
  // footprint centre on the ground.
  pair.angle_deg = static_cast<float>(
      std::acos(std::clamp(fa.ray.dot(fb.ray), -1.0, 1.0)) * 180.0 / M_PI);
  // SOC with either image as the target.
  auto passes = [&](const ImageFrame& f) {
    const Eigen::Vector2d o = EnvelopeIn(overlap, count, f.axis);
    return o.x() >= ratio * f.envelope.x() && o.y() >= ratio * f.envelope.y();
  };
  pair.soc = passes(fa) || passes(fb);
  return pair;
}

uint32_t Partner(const CandidatePair& p, uint32_t owner) {
  return p.i == owner ? p.j : p.i;
}

// Storage for the hits of one thread's searches: large blocks that never
// move (other threads read finished ranges while this one appends) and that
// go back to the system when freed (small per-image vectors would stay in
// the heap and double the peak memory of a million-image block).
class HitArena {
 public:
  // Room for `count` more pairs, contiguous; valid until the next call.
  CandidatePair* Reserve(size_t count) {
    if (blocks_.empty() || used_ + count > block_size_) {
      block_size_ =
          std::max(count, std::min<size_t>(block_size_ * 2, 1u << 22));
      blocks_.push_back(std::make_unique<CandidatePair[]>(block_size_));
      used_ = 0;
    }
    return blocks_.back().get() + used_;
  }
  void Commit(size_t count) { used_ += count; }
  int CurrentBlock() const { return static_cast<int>(blocks_.size()) - 1; }
  void Free(int block) { blocks_[block].reset(); }

 private:
  std::vector<std::unique_ptr<CandidatePair[]>> blocks_;
  size_t block_size_ = 2048;
  size_t used_ = 0;
};

// Per image: the pairs its search computed that intersect (sorted by
// partner once the search is done), and where the search stopped.
struct SearchState {
  const CandidatePair* hits = nullptr;
  uint32_t count = 0;
  int arena = -1, block = -1;  // where the hits are stored
  // Partners tested while they were searching too (rarely any), and the
  // copies this image drops as duplicates.
  std::vector<uint32_t> concurrent, dropped;
  double stop_distance = -1.0;  // squared distance of the last neighbour
  uint32_t last = UINT32_MAX;   // the last neighbour visited
};

bool FindHit(const SearchState& state, uint32_t owner, uint32_t partner) {
  const CandidatePair* end = state.hits + state.count;
  const CandidatePair* it = std::lower_bound(
      state.hits, end, partner, [owner](const CandidatePair& p, uint32_t v) {
        return Partner(p, owner) < v;
      });
  return it != end && Partner(*it, owner) == partner;
}

bool Contains(const std::vector<uint32_t>& list, uint32_t value) {
  return std::find(list.begin(), list.end(), value) != list.end();
}

}  // namespace

void SrcInterTestOptions::Check() const {
  if (max_consecutive_misses < 1) {
    throw std::invalid_argument("max_consecutive_misses (T_I) must be >= 1");
  }
  if (!(overlap_ratio >= 0 && overlap_ratio <= 1)) {
    throw std::invalid_argument("overlap_ratio (R_o) must lie in [0, 1]");
  }
  if (max_neighbors < 1)
    throw std::invalid_argument("max_neighbors must be >= 1");
}

CandidatePair EvaluatePair(const std::vector<FootprintInput>& images,
                           uint32_t i, uint32_t j, double overlap_ratio) {
  return Evaluate(i, images[i], MakeFrame(images[i]), j, images[j],
                  MakeFrame(images[j]), overlap_ratio);
}

namespace {

// Interleaves the bits of two 21-bit coordinates (Z-order curve).
uint64_t MortonCode(uint32_t x, uint32_t y) {
  auto spread = [](uint64_t v) {
    v &= 0x1fffff;
    v = (v | v << 32) & 0x1f00000000ffffULL;
    v = (v | v << 16) & 0x1f0000ff0000ffULL;
    v = (v | v << 8) & 0x100f00f00f00f00fULL;
    v = (v | v << 4) & 0x10c30c30c30c30c3ULL;
    v = (v | v << 2) & 0x1249249249249249ULL;
    return v;
  };
  return spread(x) | spread(y) << 1;
}

SrcInterTestResult SearchInOrder(const std::vector<FootprintInput>& images,
                                 const SrcInterTestOptions& options);

}  // namespace

SrcInterTestResult SrcInterTest(const std::vector<FootprintInput>& images,
                                const SrcInterTestOptions& options) {
  options.Check();
  const uint32_t n = static_cast<uint32_t>(images.size());
  // Search in Z-order of the footprint centres: neighbours then lie close in
  // memory (a million footprints do not fit in cache), and the threads work
  // on separate parts of the block. Indices are mapped back at the end.
  Box2 box = Box2::Empty();
  for (const auto& image : images) box.Extend(image.center);
  const double scale =
      double((1u << 21) - 1) / std::max({box.Width(), box.Height(), 1e-9});
  std::vector<std::pair<uint64_t, uint32_t>> keyed(n);
  for (uint32_t i = 0; i < n; ++i) {
    const Eigen::Vector2d q = (images[i].center - box.min) * scale;
    keyed[i] = {
        MortonCode(static_cast<uint32_t>(q.x()), static_cast<uint32_t>(q.y())),
        i};
  }
  std::sort(keyed.begin(), keyed.end());
  std::vector<FootprintInput> ordered;
  ordered.reserve(n);
  for (const auto& [key, index] : keyed) ordered.push_back(images[index]);
  SrcInterTestResult result = SearchInOrder(ordered, options);
  for (CandidatePair& pair : result.pairs) {
    const uint32_t a = keyed[pair.i].second, b = keyed[pair.j].second;
    pair.i = std::min(a, b);
    pair.j = std::max(a, b);
  }
  return result;
}

namespace {

// SDC's four-quadrant indicator (Q_1..Q_4; Q_5 = the number of zeros) and
// the non-intersection counter of one search (Eq. 2-3).
class SdcIndicator {
 public:
  explicit SdcIndicator(int max_misses) : max_misses_(max_misses) {}

  // After a test in quadrant q: true when the search stops.
  bool Update(int q, bool hit) {
    if (hit) {
      any_hit_ = true;
      misses_ = 0;
      if (!quadrant_hit_[q]) quadrant_hit_[q] = true, --zeros_;
    } else {
      ++misses_;
      if (quadrant_hit_[q]) quadrant_hit_[q] = false, ++zeros_;
    }
    // Before the first hit all four are zero by construction.
    return (any_hit_ && zeros_ == 4) || misses_ > max_misses_;
  }

 private:
  int max_misses_;
  bool quadrant_hit_[4] = {false, false, false, false};
  int zeros_ = 4;
  bool any_hit_ = false;
  int misses_ = 0;
};

// The intersection tests over images in search order, on all cores: each
// thread's searches store their hits in its own arena, and a pair found by
// two simultaneous searches is kept once.
class OrderedSearch {
 public:
  OrderedSearch(const std::vector<FootprintInput>& images,
                const SrcInterTestOptions& options)
      : images_(images),
        options_(options),
        n_(static_cast<uint32_t>(images.size())),
        frames_(n_),
        states_(n_),
        phase_(n_) {
    ParallelFor(n_, options.num_threads, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        if (images[i].valid) frames_[i] = MakeFrame(images[i]);
      }
    });
    for (auto& p : phase_) p.store(0, std::memory_order_relaxed);
  }

  SrcInterTestResult Run() {
    if (options_.use_sdc) {
      SearchAll();
    } else {
      TestAll();
    }
    DropConcurrentCopies();
    SrcInterTestResult result;
    result.pairs = Collect();
    result.intersection_tests = tests_.load();
    result.neighbors_visited = visited_.load();
    result.images_capped = capped_.load();
    return result;
  }

 private:
  // What one thread's searches share: its arena and scratch vectors.
  struct ThreadWork {
    int arena_id = -1;
    HitArena* arena = nullptr;
    std::vector<CandidatePair> hits;
    std::vector<std::pair<uint32_t, double>> found;
    double previous_stop_ratio = 0;  // of its previous search
    uint64_t tests = 0, visited = 0;
  };

  ThreadWork NewThreadWork() {
    std::lock_guard<std::mutex> lock(arenas_mutex_);
    arenas_.push_back(std::make_unique<HitArena>());
    ThreadWork work;
    work.arena_id = static_cast<int>(arenas_.size()) - 1;
    work.arena = arenas_.back().get();
    return work;
  }

  // Copies one image's hits into its thread's arena.
  static void Store(SearchState& state, ThreadWork& work) {
    CandidatePair* out = work.arena->Reserve(work.hits.size());
    std::copy(work.hits.begin(), work.hits.end(), out);
    work.arena->Commit(work.hits.size());
    state.hits = out;
    state.count = static_cast<uint32_t>(work.hits.size());
    state.arena = work.arena_id;
    state.block = work.arena->CurrentBlock();
  }

  CandidatePair Test(uint32_t t, uint32_t other) const {
    return Evaluate(t, images_[t], frames_[t], other, images_[other],
                    frames_[other], options_.overlap_ratio);
  }

  // The exhaustive test: each pair once, in any order.
  void TestAll() {
    ParallelFor(n_, options_.num_threads, [&](size_t begin, size_t end) {
      ThreadWork work = NewThreadWork();
      for (size_t t = begin; t < end; ++t) {
        work.hits.clear();
        if (images_[t].valid) {
          for (uint32_t other = static_cast<uint32_t>(t) + 1; other < n_;
               ++other) {
            const CandidatePair pair = Test(static_cast<uint32_t>(t), other);
            ++work.tests;
            if (pair.area > 0) work.hits.push_back(pair);
          }
        }
        Store(states_[t], work);
      }
      tests_.fetch_add(work.tests);
      visited_.fetch_add(work.tests);
    });
  }

  void SearchAll() {
    CenterCloud cloud{&images_};
    const KdTree tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
    ParallelFor(n_, options_.num_threads, [&](size_t begin, size_t end) {
      ThreadWork work = NewThreadWork();
      for (size_t t = begin; t < end; ++t) {
        work.hits.clear();
        if (images_[t].valid) {
          phase_[t].store(1, std::memory_order_release);
          Search(tree, static_cast<uint32_t>(t), work);
        }
        Store(states_[t], work);
        phase_[t].store(2, std::memory_order_release);
      }
      tests_.fetch_add(work.tests);
      visited_.fetch_add(work.visited);
    });
  }

  // Whether `other` (in `other_phase`) intersects target t, from other's
  // finished search where it reached t; nullopt when it did not (t must
  // test it).
  std::optional<bool> KnownResult(uint32_t t, uint32_t other,
                                  uint8_t other_phase, double distance) const {
    if (!images_[other].valid) return false;  // no footprint
    if (other_phase != 2) return std::nullopt;
    const SearchState& done = states_[other];
    if (FindHit(done, other, t)) return true;
    if (distance < done.stop_distance ||
        (distance == done.stop_distance && done.last == t)) {
      return false;  // it tested t and missed
    }
    return std::nullopt;
  }

  // One target's search: neighbours in growing discs, sorted by distance,
  // until the SDC stops it, so the work per image follows the local
  // density, not n. The first disc is the footprint's radius (its farthest
  // vertex from the centre) scaled by where the thread's previous search
  // stopped, so that one query is usually enough; discs grow by 1.5.
  void Search(const KdTree& tree, uint32_t t, ThreadWork& work) {
    const FootprintInput& target = images_[t];
    SearchState& state = states_[t];
    const nanoflann::SearchParams sorted(32, 0.0f, true);
    const uint32_t limit = static_cast<uint32_t>(options_.max_neighbors);
    SdcIndicator sdc(options_.max_consecutive_misses);
    double radius = 0;
    for (const auto& v : target.polygon.vertices) {
      radius = std::max(radius, (v - target.center).norm());
    }
    const double footprint_radius = std::max(radius, 1e-3);
    radius = std::max(footprint_radius,
                      1.1 * work.previous_stop_ratio * footprint_radius);
    double last_distance = -1.0;
    std::vector<uint32_t> at_last_distance;
    uint32_t walked = 0;
    bool stopped = false;
    while (!stopped) {
      work.found.clear();
      const size_t got = tree.radiusSearch(target.center.data(),
                                           radius * radius, work.found, sorted);
      // The discs overlap: skip what the smaller one gave.
      auto next = std::lower_bound(
          work.found.begin(), work.found.end(), last_distance,
          [](const auto& entry, double d) { return entry.second < d; });
      for (; next != work.found.end() && !stopped; ++next) {
        const auto [other, distance] = *next;
        if (other == t) continue;
        if (distance == last_distance && Contains(at_last_distance, other)) {
          continue;
        }
        if (walked >= limit) {
          capped_.fetch_add(1, std::memory_order_relaxed);
          stopped = true;
          break;
        }
        ++walked;
        if (distance != last_distance) at_last_distance.clear();
        last_distance = distance;
        at_last_distance.push_back(other);
        ++work.visited;
        stopped = sdc.Update(Quadrant(images_[other].center - target.center),
                             TestNeighbour(t, other, distance, work));
      }
      if (stopped || got >= n_) break;  // done, or every image seen
      radius *= 1.5;
    }
    if (last_distance > 0) {
      work.previous_stop_ratio = std::sqrt(last_distance) / footprint_radius;
    }
    state.last =
        at_last_distance.empty() ? UINT32_MAX : at_last_distance.back();
    state.stop_distance = last_distance;
    // Sorted by partner for the lookups of later searches.
    std::sort(work.hits.begin(), work.hits.end(),
              [t](const CandidatePair& a, const CandidatePair& b) {
                return Partner(a, t) < Partner(b, t);
              });
  }

  // Whether neighbour `other` intersects target t: reused from other's
  // search where it reached t, else tested (a hit goes to t's hits).
  bool TestNeighbour(uint32_t t, uint32_t other, double distance,
                     ThreadWork& work) {
    const uint8_t other_phase = phase_[other].load(std::memory_order_acquire);
    if (const auto known = KnownResult(t, other, other_phase, distance)) {
      return *known;
    }
    const CandidatePair pair = Test(t, other);
    ++work.tests;
    if (pair.area <= 0) return false;
    work.hits.push_back(pair);
    if (other_phase == 1) states_[t].concurrent.push_back(other);
    return true;
  }

  // Drops the second copy of a pair that two simultaneous searches both
  // computed: a copy made while the partner was searching goes when the
  // partner kept a copy not made so, or when both were and the partner has
  // the lower index.
  void DropConcurrentCopies() {
    for (uint32_t t = 0; t < n_; ++t) {
      SearchState& s = states_[t];
      for (uint32_t p : s.concurrent) {
        if (FindHit(states_[p], p, t) &&
            (!Contains(states_[p].concurrent, t) || p < t)) {
          s.dropped.push_back(p);
        }
      }
    }
  }

  // The pairs in image order; each arena block is freed once read, so the
  // peak stays near one copy of the pairs.
  std::vector<CandidatePair> Collect() {
    size_t total = 0;
    for (const SearchState& s : states_) total += s.count - s.dropped.size();
    std::vector<CandidatePair> pairs;
    pairs.reserve(total);
    std::vector<int> last_block(arenas_.size(), 0);
    for (uint32_t t = 0; t < n_; ++t) {
      const SearchState& s = states_[t];
      if (s.arena < 0) continue;
      HitArena& arena = *arenas_[s.arena];
      while (last_block[s.arena] < s.block) arena.Free(last_block[s.arena]++);
      for (uint32_t r = 0; r < s.count; ++r) {
        if (!s.dropped.empty() && Contains(s.dropped, Partner(s.hits[r], t)))
          continue;
        pairs.push_back(s.hits[r]);
      }
    }
    arenas_.clear();
    std::vector<SearchState>().swap(states_);
    return pairs;
  }

  const std::vector<FootprintInput>& images_;
  const SrcInterTestOptions& options_;
  const uint32_t n_;
  std::vector<ImageFrame> frames_;
  std::vector<SearchState> states_;
  // Per image: 0 = not started, 1 = searching, 2 = done (its state final).
  std::vector<std::atomic<uint8_t>> phase_;
  std::mutex arenas_mutex_;
  std::vector<std::unique_ptr<HitArena>> arenas_;
  std::atomic<uint64_t> tests_{0}, visited_{0};
  std::atomic<int> capped_{0};
};

SrcInterTestResult SearchInOrder(const std::vector<FootprintInput>& images,
                                 const SrcInterTestOptions& options) {
  if (images.size() < 2) return {};
  return OrderedSearch(images, options).Run();
}

}  // namespace
}  // namespace obsfm
