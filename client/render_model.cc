#include "client/render_model.h"

#include <algorithm>
#include <limits>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "absl/strings/str_cat.h"

namespace lrod::client {

cv::Mat RenderViews(const results::ColoredCloud& cloud, int view_pixels, int point_pixels) {
  cv::Mat out(view_pixels, 3 * view_pixels, CV_8UC3, cv::Scalar(32, 32, 32));
  if (cloud.points.empty()) return out;
  Eigen::Vector3f lo = cloud.points[0], hi = cloud.points[0];
  for (const auto& p : cloud.points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3f centre = (lo + hi) / 2.0f;
  const float extent = std::max((hi - lo).maxCoeff(), 1e-6f);
  const float scale = 0.9f * static_cast<float>(view_pixels) / extent;
  // View k: image axes (u, v) and the depth axis d, in world coordinates.
  struct View {
    int u, v, d;
  };
  const View views[3] = {{0, 1, 2}, {0, 2, 1}, {1, 2, 0}};
  for (int k = 0; k < 3; ++k) {
    cv::Mat depth(view_pixels, view_pixels, CV_32F, cv::Scalar(std::numeric_limits<float>::infinity()));
    cv::Mat view = out(cv::Rect(k * view_pixels, 0, view_pixels, view_pixels));
    for (size_t i = 0; i < cloud.points.size(); ++i) {
      const Eigen::Vector3f q = cloud.points[i] - centre;
      const int u = static_cast<int>(view_pixels / 2 + q[views[k].u] * scale);
      const int v = static_cast<int>(view_pixels / 2 - q[views[k].v] * scale);
      const float d = q[views[k].d];
      for (int dv = 0; dv < point_pixels; ++dv) {
        for (int du = 0; du < point_pixels; ++du) {
          const int x = u + du, y = v + dv;
          if (x < 0 || y < 0 || x >= view_pixels || y >= view_pixels) continue;
          if (d >= depth.at<float>(y, x)) continue;
          depth.at<float>(y, x) = d;
          const auto& c = cloud.colors[i];
          view.at<cv::Vec3b>(y, x) = cv::Vec3b(c[2], c[1], c[0]);  // RGB -> OpenCV's BGR
        }
      }
    }
    if (k > 0) cv::line(out, {k * view_pixels, 0}, {k * view_pixels, view_pixels - 1}, cv::Scalar(90, 90, 90));
  }
  return out;
}

absl::Status WriteViews(const results::ColoredCloud& cloud, const std::string& path, int view_pixels) {
  const cv::Mat image = RenderViews(cloud, view_pixels);
  try {
    if (!cv::imwrite(path, image)) return absl::InternalError(absl::StrCat("cannot write ", path));
  } catch (const cv::Exception& e) {
    return absl::InvalidArgumentError(absl::StrCat("cannot write ", path, ": ", e.what()));
  }
  return absl::OkStatus();
}

}  // namespace lrod::client
