#include "client/render_model.h"

#include <gtest/gtest.h>

namespace lrod::client {
namespace {

// Two points on the world x axis, 1 m apart: red at x = 0, blue at x = 1. Looking down -z (first
// view), red lands left of blue on the middle row, and the largest extent spans 90% of the view.
TEST(RenderViews, PlacesPointsByOrthographicProjectionWithColour) {
  results::ColoredCloud cloud;
  cloud.points = {{0, 0, 0}, {1, 0, 0}};
  cloud.colors = {{255, 0, 0}, {0, 0, 255}};
  const cv::Mat image = RenderViews(cloud, 100, 1);
  ASSERT_EQ(image.cols, 300);
  ASSERT_EQ(image.rows, 100);
  EXPECT_EQ(image.at<cv::Vec3b>(50, 5), cv::Vec3b(0, 0, 255));   // BGR red at u = 50 - 45
  EXPECT_EQ(image.at<cv::Vec3b>(50, 95), cv::Vec3b(255, 0, 0));  // BGR blue at u = 50 + 45
  EXPECT_EQ(image.at<cv::Vec3b>(50, 50), cv::Vec3b(32, 32, 32));  // background between them
}

// Of two points on one pixel the nearer is drawn: the viewer sits on the negative side of the
// depth axis, so the point with the smaller coordinate along it is in front.
TEST(RenderViews, NearerPointHidesFartherOne) {
  results::ColoredCloud cloud;
  cloud.points = {{0, 0, 1}, {0, 0, 0}, {1, 1, 0.5}};
  cloud.colors = {{0, 255, 0}, {255, 255, 255}, {0, 0, 0}};
  const cv::Mat image = RenderViews(cloud, 100, 1);
  EXPECT_EQ(image.at<cv::Vec3b>(95, 5), cv::Vec3b(255, 255, 255));
}

}  // namespace
}  // namespace lrod::client
