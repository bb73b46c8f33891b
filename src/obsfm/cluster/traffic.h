#pragma once

#include <cstddef>
#include <string>

namespace obsfm {

// What went over a distributed run's links in one stage (the figures of
// its communication).
struct ClusterTraffic {
  int workers = 0;            // 0: the stage ran in this process
  size_t bytes_sent = 0;      // to the workers
  size_t bytes_received = 0;  // from them
  size_t images_sent = 0;     // features sent for matching (all workers)
  size_t images_shared = 0;   // images whose pairs went to several workers
};

// "2 workers, 1.2 MB out, 35.0 MB back (1.75 MB an image)": the traffic
// per `item` ("image", "pair") of the `items` done; "" without workers.
std::string DescribeTraffic(const ClusterTraffic& traffic, size_t items,
                            const std::string& item);

}  // namespace obsfm
