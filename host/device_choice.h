#pragma once

#include <string>
#include <vector>

namespace obsfm {

// The device `request` names (its decimal index, or a substring of its
// name), or with an empty request the eligible device of lowest rank (a GPU
// before a CPU); -1 when none fits. Info has `index` and `name`.
template <typename Info, typename Eligible, typename Rank>
int ChooseDeviceFor(const std::vector<Info>& devices,
                    const std::string& request, Eligible eligible, Rank rank) {
  int best = -1;
  for (const Info& d : devices) {
    if (!eligible(d)) continue;
    if (!request.empty()) {
      if (std::to_string(d.index) == request ||
          d.name.find(request) != std::string::npos) {
        return d.index;
      }
    } else if (best < 0 || rank(d) < rank(devices[best])) {
      best = d.index;
    }
  }
  return best;
}

}  // namespace obsfm
