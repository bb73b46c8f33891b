#include "obsfm/priors/rig.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "obsfm/geometry/rolling_shutter.h"
#include "obsfm/priors/attitude.h"
#include "obsfm/util/error.h"
#include "obsfm/util/json_lines.h"
#include "obsfm/util/json_text.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"

namespace obsfm {
namespace {

using nlohmann::json;

// Line of the byte at `offset` (1-based lines).
int LineOfOffset(const std::string& text, size_t offset) {
  int line = 1;
  for (size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') ++line;
  }
  return line;
}

class RigParser {
 public:
  RigParser(const std::string& text, const std::string& path)
      : text_(text), path_(path) {}

  // The line of the literal a message quotes ("number overflow parsing
  // '1e999'"), 0 when it quotes none or the text does not hold it.
  int LineOfQuotedLiteral(const std::string& message) const {
    const size_t open = message.find('\'');
    const size_t close =
        open == std::string::npos ? open : message.find('\'', open + 1);
    if (close == std::string::npos || close == open + 1) return 0;
    const size_t at = text_.find(message.substr(open + 1, close - open - 1));
    return at == std::string::npos ? 0 : LineOfOffset(text_, at);
  }

  Rig Parse() {
    CheckJsonLimits(text_, path_);
    json root;
    try {
      root = json::parse(text_);
    } catch (const json::parse_error& e) {
      const int line = LineOfOffset(text_, e.byte > 0 ? e.byte - 1 : 0);
      std::string what = e.what();
      const size_t pos = what.find("error while parsing");
      throw InputError(
          path_, line,
          "invalid JSON: " +
              (pos != std::string::npos ? what.substr(pos) : what));
    } catch (const json::exception& e) {
      // Parsed but not representable (a number such as 1e400): the library's
      // message without its "[json.exception...]" prefix.
      std::string what = e.what();
      const size_t end = what.find("] ");
      if (end != std::string::npos) what = what.substr(end + 2);
      throw InputError(path_, LineOfQuotedLiteral(what),
                       "invalid JSON: " + what);
    }
    lines_ = JsonPointerLines(text_);
    if (!root.is_object()) Fail("", "the rig file must hold a JSON object");
    static const std::set<std::string> kTopKeys = {"cameras",
                                                   "ground_elevation"};
    WarnUnknownKeys(root, "", kTopKeys);

    Rig rig;
    if (!root.contains("cameras") || !root["cameras"].is_array() ||
        root["cameras"].empty()) {
      Fail("/cameras", "\"cameras\" must be a non-empty array");
    }
    const json& cameras = root["cameras"];
    std::set<std::string> ids;
    for (size_t i = 0; i < cameras.size(); ++i) {
      const std::string ptr = "/cameras/" + std::to_string(i);
      RigCamera camera = ParseCamera(cameras[i], ptr, cameras.size());
      if (!ids.insert(camera.id).second) {
        Fail(ptr + "/id", "duplicate camera id \"" + camera.id + "\"");
      }
      rig.cameras.push_back(std::move(camera));
    }
    if (root.contains("ground_elevation") &&
        !root["ground_elevation"].is_null()) {
      rig.ground_elevation = Number(root, "ground_elevation", "");
    }
    return rig;
  }

 private:
  [[noreturn]] void Fail(const std::string& pointer,
                         const std::string& message) const {
    throw InputError(path_, JsonLineOf(lines_, pointer), message);
  }

  void WarnUnknownKeys(const json& object, const std::string& pointer,
                       const std::set<std::string>& known) const {
    for (const auto& [key, value] : object.items()) {
      if (!known.count(key)) {
        spdlog::warn("{}:{}: unknown key \"{}\" ignored", path_,
                     JsonLineOf(lines_, pointer + "/" + key), key);
      }
    }
  }

  double Number(const json& object, const std::string& key,
                const std::string& pointer) const {
    const json& value = object.at(key);
    if (!value.is_number()) {
      Fail(pointer + "/" + key, "\"" + key + "\" must be a number");
    }
    const double v = value.get<double>();
    if (!std::isfinite(v)) {
      Fail(pointer + "/" + key, "\"" + key + "\" must be finite");
    }
    return v;
  }

  double NumberOr(const json& object, const std::string& key,
                  const std::string& pointer, double fallback) const {
    if (!object.contains(key) || object[key].is_null()) return fallback;
    return Number(object, key, pointer);
  }

  RigCamera ParseCamera(const json& c, const std::string& ptr,
                        size_t num_cameras) const {
    if (!c.is_object()) Fail(ptr, "a camera must be a JSON object");
    static const std::set<std::string> kKeys = {
        "id",        "width",     "height",    "focal_px",
        "focal_mm",  "sensor_mm", "cx",        "cy",
        "k1",        "k2",        "k3",        "p1",
        "p2",        "mount",     "lever_arm", "image_pattern",
        "readout_ms"};
    WarnUnknownKeys(c, ptr, kKeys);

    RigCamera camera;
    if (c.contains("id")) {
      if (!c["id"].is_string() || c["id"].get<std::string>().empty()) {
        Fail(ptr + "/id", "\"id\" must be a non-empty string");
      }
      camera.id = c["id"].get<std::string>();
    } else if (num_cameras == 1) {
      camera.id = "camera";
    } else {
      Fail(ptr, "camera has no \"id\" (required when the rig has several)");
    }

    CameraIntrinsics& in = camera.intrinsics;
    for (const char* key : {"width", "height"}) {
      if (!c.contains(key)) Fail(ptr, std::string("missing \"") + key + "\"");
      const double v = Number(c, key, ptr);
      if (v < 1 || v != std::floor(v) || v > 1e6) {
        Fail(ptr + "/" + key,
             std::string("\"") + key + "\" must be a positive whole number");
      }
      (std::string(key) == "width" ? in.width : in.height) =
          static_cast<int>(v);
    }

    const bool has_px = c.contains("focal_px");
    const bool has_mm = c.contains("focal_mm");
    if (has_px && has_mm) {
      Fail(ptr + "/focal_mm",
           "give either \"focal_px\" or \"focal_mm\", not both");
    }
    if (has_px) {
      in.focal_px = Number(c, "focal_px", ptr);
      if (in.focal_px <= 0) Fail(ptr + "/focal_px", "\"focal_px\" must be > 0");
    } else if (has_mm) {
      const double f_mm = Number(c, "focal_mm", ptr);
      if (f_mm <= 0) Fail(ptr + "/focal_mm", "\"focal_mm\" must be > 0");
      if (!c.contains("sensor_mm")) {
        Fail(ptr + "/focal_mm", "\"focal_mm\" needs \"sensor_mm\": [w, h]");
      }
      const json& s = c["sensor_mm"];
      if (!s.is_array() || s.size() != 2 || !s[0].is_number() ||
          !s[1].is_number() || s[0].get<double>() <= 0 ||
          s[1].get<double>() <= 0) {
        Fail(ptr + "/sensor_mm",
             "\"sensor_mm\" must be [width, height] in mm, both > 0");
      }
      camera.focal_mm = f_mm;
      camera.sensor_mm =
          Eigen::Vector2d(s[0].get<double>(), s[1].get<double>());
      in.focal_px = f_mm / camera.sensor_mm->x() * in.width;
    } else {
      Fail(ptr,
           "camera needs \"focal_px\", or \"focal_mm\" with \"sensor_mm\"");
    }
    in.cx = NumberOr(c, "cx", ptr, in.width / 2.0);
    in.cy = NumberOr(c, "cy", ptr, in.height / 2.0);
    in.k1 = NumberOr(c, "k1", ptr, 0.0);
    in.k2 = NumberOr(c, "k2", ptr, 0.0);
    in.k3 = NumberOr(c, "k3", ptr, 0.0);
    in.p1 = NumberOr(c, "p1", ptr, 0.0);
    in.p2 = NumberOr(c, "p2", ptr, 0.0);

    if (c.contains("mount")) {
      const json& m = c["mount"];
      const std::string mptr = ptr + "/mount";
      if (!m.is_object()) Fail(mptr, "\"mount\" must be an object");
      WarnUnknownKeys(m, mptr, {"yaw", "pitch", "roll"});
      camera.mount.yaw = NumberOr(m, "yaw", mptr, 0.0);
      camera.mount.pitch = NumberOr(m, "pitch", mptr, 0.0);
      camera.mount.roll = NumberOr(m, "roll", mptr, 0.0);
      if (std::abs(camera.mount.pitch) > 90 ||
          std::abs(camera.mount.roll) > 90) {
        Fail(mptr, "mount pitch and roll must lie in [-90, 90] degrees");
      }
    }
    if (c.contains("lever_arm")) {
      const json& l = c["lever_arm"];
      if (!l.is_array() || l.size() != 3 || !l[0].is_number() ||
          !l[1].is_number() || !l[2].is_number()) {
        Fail(ptr + "/lever_arm", "\"lever_arm\" must be [x, y, z] in metres");
      }
      camera.lever_arm = Eigen::Vector3d(l[0].get<double>(), l[1].get<double>(),
                                         l[2].get<double>());
    }
    if (c.contains("readout_ms")) {
      const double ms = Number(c, "readout_ms", ptr);
      if (!(std::isfinite(ms) && ms >= 0 && ms <= 1000 * kMaxReadoutS)) {
        Fail(ptr + "/readout_ms",
             fmt::format("\"readout_ms\" must lie in [0, {:.0f}] ms",
                         1000 * kMaxReadoutS));
      }
      camera.readout_s = ms / 1000;
      if (ms > 0) camera.readout_source = "rig";
    }
    if (c.contains("image_pattern")) {
      if (!c["image_pattern"].is_string()) {
        Fail(ptr + "/image_pattern", "\"image_pattern\" must be a string");
      }
      camera.image_pattern = c["image_pattern"].get<std::string>();
    }
    return camera;
  }

  const std::string& text_;
  const std::string& path_;
  std::map<std::string, int> lines_;
};

}  // namespace

Eigen::Matrix3d RigCamera::PlatformFromCamera() const {
  return obsfm::PlatformFromCamera(mount.yaw, mount.pitch, mount.roll);
}

int Rig::FindCamera(const std::string& id) const {
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].id == id) return static_cast<int>(i);
  }
  return -1;
}

int Rig::MatchPattern(const std::string& image_name) const {
  int found = -1;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].image_pattern.empty()) continue;
    if (GlobMatch(cameras[i].image_pattern, image_name)) {
      if (found >= 0) return -2;
      found = static_cast<int>(i);
    }
  }
  return found;
}

Rig ParseRig(const std::string& text, const std::string& path) {
  return RigParser(text, path).Parse();
}

Rig ReadRigFile(const std::string& path) {
  const TextFile file = TextFile::Read(path);
  std::string text;
  for (const auto& line : file.lines) text += line + "\n";
  return ParseRig(text, path);
}

std::string RigToJson(const Rig& rig) {
  json root;
  root["cameras"] = json::array();
  for (const RigCamera& c : rig.cameras) {
    json j;
    j["id"] = c.id;
    j["width"] = c.intrinsics.width;
    j["height"] = c.intrinsics.height;
    if (c.focal_mm && c.sensor_mm) {
      j["focal_mm"] = *c.focal_mm;
      j["sensor_mm"] = {c.sensor_mm->x(), c.sensor_mm->y()};
    } else {
      j["focal_px"] = c.intrinsics.focal_px;
    }
    j["cx"] = c.intrinsics.cx;
    j["cy"] = c.intrinsics.cy;
    j["k1"] = c.intrinsics.k1;
    j["k2"] = c.intrinsics.k2;
    j["k3"] = c.intrinsics.k3;
    j["p1"] = c.intrinsics.p1;
    j["p2"] = c.intrinsics.p2;
    j["mount"] = {
        {"yaw", c.mount.yaw}, {"pitch", c.mount.pitch}, {"roll", c.mount.roll}};
    if (!c.lever_arm.isZero()) {
      j["lever_arm"] = {c.lever_arm.x(), c.lever_arm.y(), c.lever_arm.z()};
    }
    if (!c.image_pattern.empty()) j["image_pattern"] = c.image_pattern;
    if (c.readout_s > 0) j["readout_ms"] = 1000 * c.readout_s;
    root["cameras"].push_back(j);
  }
  if (rig.ground_elevation) root["ground_elevation"] = *rig.ground_elevation;
  return JsonText(root) + "\n";
}

void WriteRigFile(const Rig& rig, const std::string& path) {
  WriteFileAtomically(path, RigToJson(rig));
}

}  // namespace obsfm
