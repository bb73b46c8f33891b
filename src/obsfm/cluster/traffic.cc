#include "obsfm/cluster/traffic.h"

#include <fmt/format.h>

namespace obsfm {

std::string DescribeTraffic(const ClusterTraffic& t, size_t items,
                            const std::string& item) {
  if (t.workers == 0) return "";
  const double mb = 1.0 / (1 << 20);
  std::string s =
      fmt::format("{} workers, {:.1f} MB out, {:.1f} MB back", t.workers,
                  t.bytes_sent * mb, t.bytes_received * mb);
  if (items > 0) {
    s += fmt::format(
        " ({:.3f} MB a{} {} both ways)",
        (t.bytes_sent + t.bytes_received) * mb / items,
        item.empty() || std::string("aeiou").find(item[0]) == std::string::npos
            ? ""
            : "n",
        item);
  }
  if (t.images_sent > 0) {
    s += fmt::format("; {} image features sent, {} images on several workers",
                     t.images_sent, t.images_shared);
  }
  return s;
}

}  // namespace obsfm
