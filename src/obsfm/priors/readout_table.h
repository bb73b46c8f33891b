#pragma once

#include <optional>
#include <string>

namespace obsfm {

// The frame readout time (seconds) of a rolling-shutter camera model by its
// EXIF make and model (case and surrounding spaces ignored), for cameras that
// write none in their metadata; nullopt for models not in the table. The
// values are OpenDroneMap's measurements (opendm/rollingshutter.py, made with
// its RSCalibration method: an LED blinking at 1 kHz photographed at the
// fastest shutter speed, one band a millisecond).
std::optional<double> TableReadoutS(const std::string& make,
                                    const std::string& model);

}  // namespace obsfm
