#pragma once
// A picture of a model for people without a point-cloud viewer: three orthographic views of the
// coloured points, side by side on a dark background: the x-y plane seen along +z, x-z along +y,
// y-z along +x (the viewer on the negative side of the depth axis, so the point with the smaller
// coordinate is in front), each with a z-buffer.

#include <string>

#include <opencv2/core/mat.hpp>

#include "absl/status/status.h"
#include "results/results.h"

namespace lrod::client {

// Each view is `view_pixels` square; the model's largest extent fills 90% of it. Points are
// drawn as `point_pixels` squares. An empty cloud gives three empty views.
cv::Mat RenderViews(const results::ColoredCloud& cloud, int view_pixels = 320, int point_pixels = 2);

// RenderViews into a PNG (or any format OpenCV writes, by extension). Errors name the path.
absl::Status WriteViews(const results::ColoredCloud& cloud, const std::string& path, int view_pixels = 320);

}  // namespace lrod::client
