// libFuzzer target: KITTI odometry calib.txt and raw calib_cam_to_cam.txt.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/common/error.h"
#include "core/io/kitti_calib.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const auto calib = devo::KittiOdometryCalib::Parse(text, "calib.txt");
    for (int cam = 0; cam < 4; ++cam) {
      try {
        (void)calib.Camera(cam, 1242, 375);
        (void)calib.CentreInCam0(cam);
      } catch (const devo::InputError&) {
      }
    }
  } catch (const devo::InputError&) {
  }
  try {
    const auto raw = devo::KittiRawCamToCam::Parse(text, "calib_cam_to_cam.txt");
    for (int cam = 0; cam < 4; ++cam) {
      try {
        (void)raw.Camera(cam, 640, 192);
      } catch (const devo::InputError&) {
      }
    }
  } catch (const devo::InputError&) {
  }
  return 0;
}
