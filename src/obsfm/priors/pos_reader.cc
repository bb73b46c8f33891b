#include "obsfm/priors/pos_reader.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <map>
#include <unordered_map>

#include "obsfm/util/error.h"
#include "obsfm/util/string_util.h"
#include "obsfm/util/text_file.h"
#include "obsfm/util/threading.h"

namespace obsfm {
namespace {

const char* const kKnownColumns[] = {
    "image", "lat",    "lon",      "alt",     "x",     "y",
    "z",     "yaw",    "pitch",    "roll",    "omega", "phi",
    "kappa", "camera", "sigma_xy", "sigma_z", "time"};

bool IsCommentOrBlank(const std::string& line) {
  const std::string_view t = Trim(line);
  return t.empty() || t.front() == '#';
}

class PosParser {
 public:
  PosParser(const std::vector<std::string>& lines, const std::string& path)
      : lines_(lines), path_(path) {}

  PosData Parse() {
    size_t i = 0;
    while (i < lines_.size() && IsCommentOrBlank(lines_[i])) ++i;
    if (i == lines_.size()) {
      throw InputError(path_, 0, "no header row (the file is empty)");
    }
    ParseHeader(lines_[i], static_cast<int>(i + 1));

    PosData pos;
    pos.source = path_;
    pos.geodetic = geodetic_;
    std::vector<int> row_lines;
    for (++i; i < lines_.size(); ++i) {
      if (!IsCommentOrBlank(lines_[i]))
        row_lines.push_back(static_cast<int>(i + 1));
    }
    // Rows are independent: parse them in parallel (a 1M-image log in well
    // under a second); the first error in file order is reported.
    pos.records.resize(row_lines.size());
    std::vector<std::optional<InputError>> errors(row_lines.size());
    ParallelFor(row_lines.size(), 0, [&](size_t begin, size_t end) {
      for (size_t r = begin; r < end; ++r) {
        try {
          pos.records[r] = ParseRow(lines_[row_lines[r] - 1], row_lines[r]);
        } catch (const InputError& e) {
          errors[r] = e;
          return;
        }
      }
    });
    for (const auto& error : errors) {
      if (error) throw *error;
    }
    std::unordered_map<std::string_view, int> first_line;
    first_line.reserve(pos.records.size());
    for (const PosRecord& record : pos.records) {
      const auto [it, inserted] = first_line.emplace(record.image, record.line);
      if (!inserted) {
        throw InputError(
            path_, record.line,
            fmt::format("duplicate image \"{}\" (first on line {})",
                        EchoText(record.image), it->second));
      }
    }
    if (pos.records.empty()) {
      throw InputError(path_, static_cast<int>(lines_.size()),
                       "no image rows after the header");
    }
    return pos;
  }

 private:
  void ParseHeader(const std::string& text, int line) {
    header_line_ = line;
    const auto fields = SplitCsvLine(text);
    if (!fields) throw InputError(path_, line, "unterminated quote in header");
    std::vector<std::string> unknown;
    for (size_t c = 0; c < fields->size(); ++c) {
      const std::string name = ToLower((*fields)[c]);
      if (name.empty()) {
        throw InputError(path_, line,
                         fmt::format("header column {} has no name", c + 1));
      }
      if (!column_.emplace(name, static_cast<int>(c)).second) {
        throw InputError(
            path_, line,
            fmt::format("duplicate column \"{}\"", EchoText(name, 40)));
      }
      bool known = false;
      for (const char* k : kKnownColumns) known |= (name == k);
      if (!known) unknown.push_back("\"" + EchoText(name, 40) + "\"");
    }
    // One warning however many: a header of a million columns gave a
    // million lines.
    if (!unknown.empty()) {
      spdlog::warn("{}:{}: {} unknown column{} ignored: {}", path_, line,
                   unknown.size(), unknown.size() == 1 ? "" : "s",
                   JoinFirst(unknown, 5));
    }
    num_columns_ = fields->size();
    if (!Has("image")) {
      throw InputError(path_, line, "missing required column \"image\"");
    }
    const int geo = CountOf({"lat", "lon", "alt"});
    const int local = CountOf({"x", "y", "z"});
    if (geo > 0 && local > 0) {
      throw InputError(path_, line,
                       "give either lat/lon/alt or x/y/z columns, not both");
    }
    if (geo == 0 && local == 0) {
      throw InputError(path_, line,
                       "missing position columns: lat, lon, alt (or x, y, z)");
    }
    geodetic_ = geo > 0;
    RequireAll(geodetic_ ? std::vector<std::string>{"lat", "lon", "alt"}
                         : std::vector<std::string>{"x", "y", "z"},
               "position");
    const int ypr = CountOf({"yaw", "pitch", "roll"});
    const int opk = CountOf({"omega", "phi", "kappa"});
    if (ypr > 0 && opk > 0) {
      throw InputError(
          path_, line,
          "give either yaw/pitch/roll or omega/phi/kappa, not both");
    }
    if (ypr > 0) {
      RequireAll({"yaw", "pitch", "roll"}, "attitude");
      attitude_ = AttitudeKind::kPlatformYpr;
      angle_columns_ = {"yaw", "pitch", "roll"};
    } else if (opk > 0) {
      RequireAll({"omega", "phi", "kappa"}, "attitude");
      attitude_ = AttitudeKind::kCameraOpk;
      angle_columns_ = {"omega", "phi", "kappa"};
    }
  }

  bool Has(const std::string& name) const { return column_.count(name) > 0; }

  int CountOf(const std::vector<std::string>& names) const {
    int n = 0;
    for (const auto& name : names) n += Has(name);
    return n;
  }

  void RequireAll(const std::vector<std::string>& names, const char* what) {
    for (const auto& name : names) {
      if (!Has(name)) {
        throw InputError(path_, header_line_,
                         fmt::format("{} column \"{}\" is missing ({}, {}, {} "
                                     "go together)",
                                     what, name, names[0], names[1], names[2]));
      }
    }
  }

  double Number(const std::vector<std::string>& fields, const std::string& name,
                int line) const {
    const std::string& text = fields[column_.at(name)];
    if (text.empty()) {
      throw InputError(path_, line,
                       fmt::format("column \"{}\" is empty", name));
    }
    const auto value = ParseFiniteDouble(text);
    if (!value) {
      throw InputError(
          path_, line,
          fmt::format("column \"{}\": \"{}\" is not a finite number", name,
                      EchoText(text, 40)));
    }
    return *value;
  }

  std::optional<double> OptionalPositive(const std::vector<std::string>& fields,
                                         const std::string& name,
                                         int line) const {
    if (!Has(name) || fields[column_.at(name)].empty()) return std::nullopt;
    const double v = Number(fields, name, line);
    if (v <= 0) {
      throw InputError(
          path_, line,
          fmt::format("column \"{}\" must be > 0, got {}", name, v));
    }
    return v;
  }

  PosRecord ParseRow(const std::string& text, int line) const {
    const auto fields = SplitCsvLine(text);
    if (!fields) throw InputError(path_, line, "unterminated quote");
    if (fields->size() != num_columns_) {
      throw InputError(path_, line,
                       fmt::format("expected {} columns as in the header (line "
                                   "{}), found {}",
                                   num_columns_, header_line_, fields->size()));
    }
    PosRecord r;
    r.line = line;
    r.image = (*fields)[column_.at("image")];
    if (r.image.empty()) throw InputError(path_, line, "empty image name");
    if (const std::string problem = PairListNameProblem(r.image);
        !problem.empty()) {
      throw InputError(path_, line,
                       fmt::format("\"{}\": {}", EchoText(r.image), problem));
    }
    if (geodetic_) {
      const double lat = Number(*fields, "lat", line);
      const double lon = Number(*fields, "lon", line);
      if (lat < -90 || lat > 90) {
        throw InputError(
            path_, line,
            fmt::format("latitude {} is out of range [-90, 90]", lat));
      }
      if (lon < -180 || lon > 180) {
        throw InputError(
            path_, line,
            fmt::format("longitude {} is out of range [-180, 180]", lon));
      }
      r.position = {lat, lon, Number(*fields, "alt", line)};
    } else {
      r.position = {Number(*fields, "x", line), Number(*fields, "y", line),
                    Number(*fields, "z", line)};
    }
    r.attitude = attitude_;
    for (int k = 0; k < 3 && attitude_ != AttitudeKind::kNone; ++k) {
      r.angles[k] = Number(*fields, angle_columns_[k], line);
      // One turn either way: a yaw of 1e308 is no angle (its sine is
      // noise) and made NaN centres downstream.
      if (std::abs(r.angles[k]) > 360) {
        throw InputError(
            path_, line,
            fmt::format("{} {} is out of range [-360, 360] deg",
                        angle_columns_[k], ShortNumber(r.angles[k])));
      }
    }
    if (attitude_ == AttitudeKind::kPlatformYpr && std::abs(r.angles[1]) > 90) {
      throw InputError(
          path_, line,
          fmt::format("pitch {} is out of range [-90, 90]", r.angles[1]));
    }
    if (Has("camera")) r.camera = (*fields)[column_.at("camera")];
    r.sigma_xy = OptionalPositive(*fields, "sigma_xy", line);
    r.sigma_z = OptionalPositive(*fields, "sigma_z", line);
    if (Has("time") && !(*fields)[column_.at("time")].empty()) {
      r.time_s = Number(*fields, "time", line);
    }
    return r;
  }

  const std::vector<std::string>& lines_;
  const std::string& path_;
  std::map<std::string, int> column_;
  size_t num_columns_ = 0;
  int header_line_ = 0;
  bool geodetic_ = false;
  AttitudeKind attitude_ = AttitudeKind::kNone;
  std::vector<std::string> angle_columns_;
};

std::string QuoteIfNeeded(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos && Trim(s) == s) return s;
  std::string out = "\"";
  for (char c : s) {
    if (c == '"') out += '"';
    out += c;
  }
  return out + "\"";
}

}  // namespace

PosData ParsePos(const std::vector<std::string>& lines,
                 const std::string& path) {
  return PosParser(lines, path).Parse();
}

PosData ReadPosFile(const std::string& path) {
  return ParsePos(TextFile::Read(path).lines, path);
}

std::string PosToCsv(const PosData& pos) {
  if (pos.records.empty()) return "";
  const AttitudeKind kind = pos.records.front().attitude;
  bool has_camera = false, has_sigma_xy = false, has_sigma_z = false;
  bool has_time = false;
  for (const PosRecord& r : pos.records) {
    has_camera |= !r.camera.empty();
    has_time |= r.time_s.has_value();
    has_sigma_xy |= r.sigma_xy.has_value();
    has_sigma_z |= r.sigma_z.has_value();
  }
  std::string out = pos.geodetic ? "image,lat,lon,alt" : "image,x,y,z";
  if (kind == AttitudeKind::kPlatformYpr) out += ",yaw,pitch,roll";
  if (kind == AttitudeKind::kCameraOpk) out += ",omega,phi,kappa";
  if (has_camera) out += ",camera";
  if (has_sigma_xy) out += ",sigma_xy";
  if (has_sigma_z) out += ",sigma_z";
  if (has_time) out += ",time";
  out += "\n";
  out.reserve(pos.records.size() * 96);
  const char* position_format =
      pos.geodetic ? ",{:.9f},{:.9f},{:.4f}" : ",{:.4f},{:.4f},{:.4f}";
  for (const PosRecord& r : pos.records) {
    out += QuoteIfNeeded(r.image);
    out += fmt::format(fmt::runtime(position_format), r.position.x(),
                       r.position.y(), r.position.z());
    if (kind == AttitudeKind::kPlatformYpr ||
        kind == AttitudeKind::kCameraOpk) {
      out += fmt::format(",{:.5f},{:.5f},{:.5f}", r.angles.x(), r.angles.y(),
                         r.angles.z());
    }
    if (has_camera) {
      out += ',';
      out += QuoteIfNeeded(r.camera);
    }
    if (has_sigma_xy) {
      out += r.sigma_xy ? fmt::format(",{:g}", *r.sigma_xy) : std::string(",");
    }
    if (has_sigma_z) {
      out += r.sigma_z ? fmt::format(",{:g}", *r.sigma_z) : std::string(",");
    }
    if (has_time) {
      out += r.time_s ? fmt::format(",{:.6f}", *r.time_s) : std::string(",");
    }
    out += "\n";
  }
  return out;
}

void WritePosFile(const PosData& pos, const std::string& path) {
  WriteFileAtomically(path, PosToCsv(pos));
}

}  // namespace obsfm
