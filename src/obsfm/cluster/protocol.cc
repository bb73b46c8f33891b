#include "obsfm/cluster/protocol.h"

#include <stdexcept>

#include "obsfm/cluster/byte_stream.h"

namespace obsfm {
namespace {

template <typename Matrix>
void PutMatrix(ByteWriter& w, const Matrix& m) {
  w.PutBytes(m.data(), sizeof(typename Matrix::Scalar) * m.size());
}
template <typename Matrix>
void GetMatrix(ByteReader& r, Matrix* m) {
  r.GetBytes(m->data(), sizeof(typename Matrix::Scalar) * m->size());
}

void PutDescriptors(ByteWriter& w, const FeatureDescriptors& d) {
  w.Put<uint64_t>(d.rows());
  PutMatrix(w, d);
}
FeatureDescriptors GetDescriptors(ByteReader& r) {
  const uint64_t rows = r.Get<uint64_t>();
  if (rows > (uint64_t{1} << 26)) throw std::runtime_error("descriptors");
  FeatureDescriptors d(rows, 128);
  GetMatrix(r, &d);
  return d;
}

void PutFeatures(ByteWriter& w, const ImageFeatures& f) {
  w.PutVector(f.keypoints);
  PutDescriptors(w, f.descriptors);
  w.Put(f.camera);
  w.Put<uint8_t>(f.calibrated);
  w.Put<uint8_t>(f.prior.has_value());
  if (f.prior) {
    PutMatrix(w, f.prior->cam_from_world);
    PutMatrix(w, f.prior->center);
  }
}
std::shared_ptr<const ImageFeatures> GetFeatures(ByteReader& r) {
  FeatureKeypoints keypoints = r.GetVector<FeatureKeypoint>();
  FeatureDescriptors descriptors = GetDescriptors(r);
  const CameraIntrinsics camera = r.Get<CameraIntrinsics>();
  const bool calibrated = r.Get<uint8_t>();
  std::optional<CameraPose> prior;
  if (r.Get<uint8_t>()) {
    prior.emplace();
    GetMatrix(r, &prior->cam_from_world);
    GetMatrix(r, &prior->center);
  }
  return MakeImageFeatures(std::move(keypoints), std::move(descriptors), camera,
                           calibrated, prior);
}

void PutGeometry(ByteWriter& w, const TwoViewGeometry& g) {
  w.Put<int32_t>(static_cast<int32_t>(g.config));
  w.PutVector(g.inlier_matches);
  PutMatrix(w, g.F);
  PutMatrix(w, g.E);
  PutMatrix(w, g.H);
  PutMatrix(w, g.qvec);
  PutMatrix(w, g.tvec);
}
TwoViewGeometry GetGeometry(ByteReader& r) {
  TwoViewGeometry g;
  g.config = static_cast<TwoViewConfig>(r.Get<int32_t>());
  g.inlier_matches = r.GetVector<FeatureMatch>();
  GetMatrix(r, &g.F);
  GetMatrix(r, &g.E);
  GetMatrix(r, &g.H);
  GetMatrix(r, &g.qvec);
  GetMatrix(r, &g.tvec);
  return g;
}

void ExpectEnd(const ByteReader& r) {
  if (!r.AtEnd()) throw std::runtime_error("cluster message: trailing bytes");
}

}  // namespace

std::string Encode(const WorkerHello& hello) {
  ByteWriter w;
  w.Put<int32_t>(hello.threads);
  w.Put(hello.memory_budget_bytes);
  w.Put<int32_t>(hello.pairs_per_call);
  w.PutString(hello.matcher_backend);
  w.PutString(hello.settings);
  return w.Take();
}

WorkerHello DecodeHello(const std::string& bytes) {
  ByteReader r(bytes);
  WorkerHello hello;
  hello.threads = r.Get<int32_t>();
  hello.memory_budget_bytes = r.Get<uint64_t>();
  hello.pairs_per_call = r.Get<int32_t>();
  hello.matcher_backend = r.GetString();
  hello.settings = r.GetString();
  ExpectEnd(r);
  if (hello.threads < 1 || hello.pairs_per_call < 1)
    throw std::runtime_error("cluster hello: threads");
  return hello;
}

std::string Encode(const ExtractTask& task) {
  ByteWriter w;
  w.Put(task.index);
  w.PutString(task.path);
  w.PutString(task.camera.id);
  w.Put<int32_t>(task.camera.width);
  w.Put<int32_t>(task.camera.height);
  return w.Take();
}

ExtractTask DecodeExtractTask(const std::string& bytes) {
  ByteReader r(bytes);
  ExtractTask task;
  task.index = r.Get<uint64_t>();
  task.path = r.GetString();
  task.camera.id = r.GetString();
  task.camera.width = r.Get<int32_t>();
  task.camera.height = r.Get<int32_t>();
  ExpectEnd(r);
  return task;
}

std::string Encode(uint64_t index, const ExtractedImage& e) {
  ByteWriter w;
  w.Put(index);
  w.PutString(e.skip);
  w.PutString(e.fingerprint);
  w.Put<int32_t>(static_cast<int32_t>(e.backend));
  w.Put<uint8_t>(e.cpu_fallback);
  w.PutString(e.extractor_backend);
  w.PutVector(e.keypoints);
  PutDescriptors(w, e.descriptors);
  return w.Take();
}

ExtractedImage DecodeExtracted(const std::string& bytes, uint64_t* index) {
  ByteReader r(bytes);
  ExtractedImage e;
  *index = r.Get<uint64_t>();
  e.skip = r.GetString();
  e.fingerprint = r.GetString();
  e.backend = static_cast<ComputeBackend>(r.Get<int32_t>());
  e.cpu_fallback = r.Get<uint8_t>();
  e.extractor_backend = r.GetString();
  e.keypoints = r.GetVector<FeatureKeypoint>();
  e.descriptors = GetDescriptors(r);
  ExpectEnd(r);
  if (e.descriptors.rows() != static_cast<long>(e.keypoints.size())) {
    throw std::runtime_error("cluster message: keypoints and descriptors");
  }
  return e;
}

std::string Encode(const MatchBatch& batch) {
  ByteWriter w;
  w.Put(batch.index);
  w.Put<uint64_t>(batch.new_images.size());
  for (const auto& [id, features] : batch.new_images) {
    w.Put(id);
    PutFeatures(w, *features);
  }
  w.PutVector(batch.release);
  w.Put<uint64_t>(batch.pairs.size());
  for (const auto& [a, b] : batch.pairs) {
    w.Put(a);
    w.Put(b);
  }
  return w.Take();
}

MatchBatch DecodeMatchBatch(const std::string& bytes) {
  ByteReader r(bytes);
  MatchBatch batch;
  batch.index = r.Get<uint64_t>();
  const uint64_t n = r.Get<uint64_t>();
  for (uint64_t i = 0; i < n; ++i) {
    const int64_t id = r.Get<int64_t>();
    batch.new_images.emplace_back(id, GetFeatures(r));
  }
  batch.release = r.GetVector<int64_t>();
  const uint64_t num_pairs = r.Get<uint64_t>();
  for (uint64_t i = 0; i < num_pairs; ++i) {
    const int64_t a = r.Get<int64_t>();
    batch.pairs.emplace_back(a, r.Get<int64_t>());
  }
  ExpectEnd(r);
  return batch;
}

std::string Encode(const MatchedBatch& batch) {
  ByteWriter w;
  w.Put(batch.index);
  w.Put<uint64_t>(batch.pairs.size());
  for (const MatchedPair& m : batch.pairs) {
    w.Put(m.result.id1);
    w.Put(m.result.id2);
    w.PutVector(m.result.matches);
    PutGeometry(w, m.result.geometry);
    w.Put<uint8_t>(m.guided);
    w.Put(m.seconds);
  }
  return w.Take();
}

MatchedBatch DecodeMatchedBatch(const std::string& bytes) {
  ByteReader r(bytes);
  MatchedBatch batch;
  batch.index = r.Get<uint64_t>();
  const uint64_t n = r.Get<uint64_t>();
  for (uint64_t i = 0; i < n; ++i) {
    MatchedPair m;
    m.result.id1 = r.Get<int64_t>();
    m.result.id2 = r.Get<int64_t>();
    m.result.matches = r.GetVector<FeatureMatch>();
    m.result.geometry = GetGeometry(r);
    m.guided = r.Get<uint8_t>();
    m.seconds = r.Get<double>();
    batch.pairs.push_back(std::move(m));
  }
  ExpectEnd(r);
  return batch;
}

}  // namespace obsfm
