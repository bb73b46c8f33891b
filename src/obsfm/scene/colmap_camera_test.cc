#include "obsfm/scene/colmap_camera.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace obsfm {
namespace {

CameraIntrinsics Camera(double k1, double k2, double p1, double p2, double k3) {
  CameraIntrinsics in;
  in.width = 4000;
  in.height = 2250;
  in.focal_px = 2300.5;
  in.cx = 1999.25;
  in.cy = 1124.75;
  in.k1 = k1;
  in.k2 = k2;
  in.p1 = p1;
  in.p2 = p2;
  in.k3 = k3;
  return in;
}

void ExpectSame(const CameraIntrinsics& a, const CameraIntrinsics& b) {
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.focal_px, b.focal_px);
  EXPECT_EQ(a.cx, b.cx);
  EXPECT_EQ(a.cy, b.cy);
  EXPECT_EQ(a.k1, b.k1);
  EXPECT_EQ(a.k2, b.k2);
  EXPECT_EQ(a.p1, b.p1);
  EXPECT_EQ(a.p2, b.p2);
  EXPECT_EQ(a.k3, b.k3);
}

TEST(ColmapCamera, ParametersAreReadInEachModelsOrder) {
  // COLMAP's orders (src/colmap/sensor/models.h): f, cx, cy[, k[, k2]] and
  // fx, fy, cx, cy[, k1, k2, p1, p2[, k3, k4, k5, k6]].
  const CameraIntrinsics radial =
      IntrinsicsFromColmap(static_cast<int>(CameraModelId::kRadial),
                           {1000, 320, 240, -0.1, 0.02}, 640, 480);
  EXPECT_EQ(radial.focal_px, 1000);
  EXPECT_EQ(radial.cx, 320);
  EXPECT_EQ(radial.cy, 240);
  EXPECT_EQ(radial.k1, -0.1);
  EXPECT_EQ(radial.k2, 0.02);
  EXPECT_EQ(radial.width, 640);
  EXPECT_EQ(radial.height, 480);

  const CameraIntrinsics opencv = IntrinsicsFromColmap(
      static_cast<int>(CameraModelId::kOpenCv),
      {1000, 1010, 321, 241, -0.1, 0.02, 0.001, -0.002}, 640, 480);
  EXPECT_EQ(opencv.focal_px, 1005);  // fx and fy averaged
  EXPECT_EQ(opencv.cx, 321);
  EXPECT_EQ(opencv.cy, 241);
  EXPECT_EQ(opencv.p1, 0.001);
  EXPECT_EQ(opencv.p2, -0.002);

  const CameraIntrinsics full = IntrinsicsFromColmap(
      static_cast<int>(CameraModelId::kFullOpenCv),
      {900, 900, 320, 240, -0.1, 0.02, 0, 0, 0.003, 0, 0, 0}, 640, 480);
  EXPECT_EQ(full.k3, 0.003);

  const CameraIntrinsics pinhole =
      IntrinsicsFromColmap(static_cast<int>(CameraModelId::kSimplePinhole),
                           {800, 320, 240}, 640, 480);
  EXPECT_EQ(pinhole.focal_px, 800);
  EXPECT_FALSE(pinhole.HasDistortion());
}

TEST(ColmapCamera, WhatCannotBeReadIsRefusedNotGuessed) {
  // OPENCV_FISHEYE (5) is another projection; too few parameters; the
  // rational model's k4..k6 would be dropped silently.
  EXPECT_THROW(IntrinsicsFromColmap(5, {1, 2, 3, 4, 0, 0, 0, 0}, 10, 10),
               std::runtime_error);
  EXPECT_THROW(IntrinsicsFromColmap(static_cast<int>(CameraModelId::kRadial),
                                    {1000, 320, 240, -0.1}, 640, 480),
               std::runtime_error);
  try {
    IntrinsicsFromColmap(static_cast<int>(CameraModelId::kFullOpenCv),
                         {900, 900, 320, 240, -0.1, 0.02, 0, 0, 0, 0.5, 0, 0},
                         640, 480);
    ADD_FAILURE() << "k4 was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("k4, k5, k6"), std::string::npos)
        << e.what();
  }
}

TEST(ColmapCamera, TheSimplestModelHoldsTheCameraExactly) {
  EXPECT_EQ(SimplestColmapModel(Camera(0, 0, 0, 0, 0)),
            CameraModelId::kSimpleRadial);
  EXPECT_EQ(SimplestColmapModel(Camera(-0.1, 0, 0, 0, 0)),
            CameraModelId::kSimpleRadial);
  EXPECT_EQ(SimplestColmapModel(Camera(-0.1, 0.02, 0, 0, 0)),
            CameraModelId::kRadial);
  EXPECT_EQ(SimplestColmapModel(Camera(-0.1, 0.02, 0, 1e-4, 0)),
            CameraModelId::kOpenCv);
  EXPECT_EQ(SimplestColmapModel(Camera(-0.1, 0.02, 0, 0, 0.001)),
            CameraModelId::kFullOpenCv);
  // Each camera through its simplest model and back is the same camera.
  for (const CameraIntrinsics& in :
       {Camera(0, 0, 0, 0, 0), Camera(-0.1, 0, 0, 0, 0),
        Camera(-0.1, 0.02, 0, 0, 0), Camera(-0.1, 0.02, 3e-4, 1e-4, 0),
        Camera(-0.1, 0.02, 3e-4, 1e-4, 0.001)}) {
    const CameraModelId model = SimplestColmapModel(in);
    ExpectSame(
        IntrinsicsFromColmap(static_cast<int>(model), ColmapParams(model, in),
                             in.width, in.height),
        in);
  }
}

TEST(ColmapCamera, AModelThatCannotHoldATermIsRefusedByName) {
  const CameraIntrinsics in = Camera(-0.1, 0.02, 0, 0, 0);
  try {
    ColmapParams(CameraModelId::kSimpleRadial, in);
    ADD_FAILURE() << "SIMPLE_RADIAL took k2";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SIMPLE_RADIAL cannot hold k2"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ColmapParams(CameraModelId::kPinhole, Camera(-0.1, 0, 0, 0, 0)),
               std::invalid_argument);
  EXPECT_THROW(
      ColmapParams(CameraModelId::kRadial, Camera(-0.1, 0, 1e-4, 0, 0)),
      std::invalid_argument);
  EXPECT_EQ(ColmapParams(CameraModelId::kPinhole, Camera(0, 0, 0, 0, 0)),
            (std::vector<double>{2300.5, 2300.5, 1999.25, 1124.75}));
}

TEST(ColmapCamera, AnExportedCameraKeepsItsRowsModelWhenThatHoldsIt) {
  const CameraIntrinsics radial = Camera(-0.1, 0.02, 0, 0, 0);
  EXPECT_EQ(
      ExportColmapModel(radial, static_cast<int>(CameraModelId::kFullOpenCv)),
      CameraModelId::kFullOpenCv);
  EXPECT_EQ(ExportColmapModel(radial, static_cast<int>(CameraModelId::kOpenCv)),
            CameraModelId::kOpenCv);
  // SIMPLE_RADIAL cannot hold the refined k2: the simplest that can.
  EXPECT_EQ(
      ExportColmapModel(radial, static_cast<int>(CameraModelId::kSimpleRadial)),
      CameraModelId::kRadial);
  EXPECT_EQ(ExportColmapModel(radial, -1), CameraModelId::kRadial);
}

TEST(ColmapCamera, NamesAreTheOnesColmapWrites) {
  EXPECT_STREQ(ColmapModelName(CameraModelId::kFullOpenCv), "FULL_OPENCV");
  EXPECT_EQ(ColmapModelFromName("SIMPLE_RADIAL"), CameraModelId::kSimpleRadial);
  EXPECT_EQ(ColmapModelFromName("simple_radial"), std::nullopt);
  EXPECT_EQ(ColmapModelFromName("OPENCV_FISHEYE"), std::nullopt);
  for (const std::string& name : ColmapModelNames()) {
    ASSERT_TRUE(ColmapModelFromName(name)) << name;
    EXPECT_EQ(ColmapModelName(*ColmapModelFromName(name)), name);
  }
}

}  // namespace
}  // namespace obsfm
