#include "tilam/io/transform_file.h"

#include <cmath>
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "tilam/core/rotation.h"

#include "real_data.h"

namespace tilam {
namespace {

namespace fs = std::filesystem;

TEST(TransformFile, ReadsTheKoide3ReferenceFile) {
  TILAM_REQUIRE_REAL_DATA("koide3-gicp-pair");
  const fs::path path = test::realData("koide3-gicp-pair") / "small_gicp_T_target_source.txt";
  auto T = readTransformFile(path);
  ASSERT_TRUE(T) << T.message();
  EXPECT_NEAR(T->translation().x(), 0.488882, 1e-12);
  EXPECT_NEAR(T->translation().z(), -0.0253342, 1e-12);
  EXPECT_NEAR(T->linear()(0, 1), 0.0121483, 1e-5);
  EXPECT_TRUE((T->linear().transpose() * T->linear()).isApprox(Eigen::Matrix3d::Identity(), 1e-14));
}

TEST(TransformFile, WriteReadRoundTripIsExact) {
  const Eigen::Isometry3d T = makeTransform({12.5, -3.25, 0.125}, {0.3, -0.2, 0.1});
  const fs::path dir = TILAM_TEST_OUTPUT_DIR;
  fs::create_directories(dir);
  ASSERT_TRUE(writeTransformFile(dir / "T.txt", T));
  auto back = readTransformFile(dir / "T.txt");
  ASSERT_TRUE(back) << back.message();
  EXPECT_TRUE(back->matrix().isApprox(T.matrix(), 1e-15));
}

TEST(TransformFile, AcceptsCommasBracketsAndComments) {
  auto T = parseTransform("# T_target_source\n[1, 0, 0, 1;\n 0, 1, 0, 2;\n 0, 0, 1, 3;\n 0, 0, 0, 1]\n", "m.txt");
  ASSERT_TRUE(T) << T.message();
  EXPECT_TRUE(T->translation().isApprox(Eigen::Vector3d(1, 2, 3)));
}

TEST(TransformFile, WrongCountNamesTheFile) {
  auto T = parseTransform("1 0 0 0\n0 1 0 0\n0 0 1 0\n", "short.txt");
  ASSERT_FALSE(T);
  EXPECT_EQ(T.message(), "short.txt: expected 16 numbers (a 4x4 matrix), found 12");
}

TEST(TransformFile, BadNumberNamesLine) {
  auto T = parseTransform("1 0 0 0\n0 1 x 0\n0 0 1 0\n0 0 0 1\n", "bad.txt");
  ASSERT_FALSE(T);
  EXPECT_EQ(T.message(), "bad.txt:2: expected a number, found 'x'");
}

TEST(TransformFile, ScaleOrReflectionIsNotARigidTransform) {
  EXPECT_FALSE(parseTransform("2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", "scale.txt"));
  EXPECT_FALSE(parseTransform("-1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1", "mirror.txt"));
  EXPECT_FALSE(parseTransform("1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1", "projective.txt"));
}

TEST(TransformFile, MissingFileNamesIt) {
  auto T = readTransformFile("/nonexistent/T.txt");
  ASSERT_FALSE(T);
  EXPECT_NE(T.message().find("/nonexistent/T.txt"), std::string::npos);
}

}  // namespace
}  // namespace tilam
