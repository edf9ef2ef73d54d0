// Candidate diagnostics against ground truth: for the frames of a labelled dataset (all, or the
// indices listed in a file, e.g. a run's kept frames from catalog.json), generates the default
// candidates, computes their local descriptors and prints one TSV row per candidate: frame, id,
// pixels, objectness, extent (cm), PCA shape features, world centroid, the dominant
// ground-truth label, its share of the pixels, and whether that object is in the ground truth
// (label 0 and share 0 on a dataset without labels).
//
//   jq '.frames[].index' /tmp/run/catalog.json > /tmp/kept.txt
//   build/dev/bench/candidate_diag 'sim:kitchen?minutes=2&seed=1' /tmp/kept.txt > /tmp/cands.tsv
//
// Environment: DIAG_VISIBLE=1 prints each label's visible pixels per frame; DIAG_DUMP=FRAME
// writes that frame's candidates and depth as images and prints its planes; with it,
// DIAG_LABEL=ID prints where that label's pixels lie against each plane (a thin thing on a wall
// either stands out of the plane's tolerance or not); DIAG_SUPPORT=1 prints the candidates'
// heights over each plane; DIAG_PLANES=1 prints every frame's planes in the world frame (WPLANE
// rows), and DIAG_PLANEFILE=F, given those rows, each candidate's largest share of points on a
// plane of another frame within 60 frames (ONPL rows). All to stderr. DIAG_HEIGHTMAP=K (with
// DIAG_DUMP) draws every pixel's signed distance to the frame's plane K, within 3 cm, into
// /tmp/diag_height.png: a fit that lies between a wall and a board on it shows both, one bluish
// and one reddish.

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <set>
#include <string>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "dataset/open_dataset.h"
#include "discovery/candidate_generator.h"
#include "discovery/features.h"
#include "discovery/rgbd_cells.h"

int main(int argc, char** argv) {
  using namespace lrod;
  if (argc < 2) {
    std::fprintf(stderr, "usage: %s DATASET [FRAME_INDEX_FILE [GENERATOR_OPTIONS_JSON]]\n", argv[0]);
    return 2;
  }
  std::set<uint64_t> wanted;
  if (argc >= 3) {
    std::ifstream in(argv[2]);
    uint64_t i;
    while (in >> i) wanted.insert(i);
  }
  auto dataset = OpenDataset(argv[1]);
  if (!dataset.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(dataset.status().message()).c_str());
    return 1;
  }
  std::map<uint32_t, bool> in_gt;
  if (auto objects = (*dataset)->GroundTruthObjects(); objects.ok()) {
    for (const auto& o : *objects) in_gt[o.id] = o.in_gt;
  }
  // Optional third argument: the generator's options as JSON, e.g. '{"planes":{"world_up":[0,0,1]}}'.
  const nlohmann::json generator_options =
      argc >= 4 ? nlohmann::json::parse(argv[3], nullptr, false) : nlohmann::json(nullptr);
  auto generator = discovery::CandidateGeneratorRegistry::Builtin().Create("planes", generator_options);
  if (!generator.ok()) {
    std::fprintf(stderr, "error: %s\n", std::string(generator.status().message()).c_str());
    return 1;
  }
  if (!wanted.empty()) {
    (*dataset)->set_image_filter([&](const Frame& f) { return wanted.contains(f.index); });
  }
  std::printf("frame\tid\tpixels\tobjectness\tex0\tex1\tex2\tlin\tplan\tscat\tcx\tcy\tcz\tlabel\tshare\tin_gt\n");
  for (;;) {
    auto next = (*dataset)->Next();
    if (!next.ok()) {
      std::fprintf(stderr, "error: %s\n", std::string(next.status().message()).c_str());
      return 1;
    }
    if (!next->has_value()) break;
    Frame& frame = **next;
    if (!wanted.empty() && !wanted.contains(frame.index)) continue;
    if (getenv("DIAG_VISIBLE") != nullptr) {  // per-frame visible pixels of each label, to stderr
      std::map<uint32_t, size_t> visible;
      for (int r = 0; r < frame.labels.rows; ++r) {
        for (int col = 0; col < frame.labels.cols; ++col) {
          const uint16_t l = frame.labels.at<uint16_t>(r, col);
          if (l != 0 && frame.depth.at<float>(r, col) > 0.0f) ++visible[l];
        }
      }
      for (const auto& [l, n] : visible) {
        std::fprintf(stderr, "VIS\t%llu\t%u\t%zu\n", static_cast<unsigned long long>(frame.index), l, n);
      }
    }
    discovery::FrameContext context;
    context.frame_id = frame.index;
    auto candidates = (*generator)->Generate(frame, (*dataset)->intrinsics(), context);
    if (!candidates.ok()) return 1;
    if (const char* file = getenv("DIAG_PLANEFILE"); file != nullptr && frame.pose.has_value()) {
      // For each candidate, the largest share of its points within 0.006 + 0.002 z² m of a plane
      // that another frame within 60 frames found (WPLANE rows of DIAG_PLANES): is it structure
      // seen elsewhere?
      struct WorldPlane {
        float frame;
        Eigen::Vector3f normal;
        float d;
      };
      static const std::vector<WorldPlane> world_planes = [file] {
        std::vector<WorldPlane> planes;
        std::ifstream in(file);
        std::string tag;
        float f, nx, ny, nz, d, vertical, inliers;
        while (in >> tag >> f >> nx >> ny >> nz >> d >> vertical >> inliers) {
          planes.push_back({f, Eigen::Vector3f(nx, ny, nz), d});
        }
        return planes;
      }();
      const Eigen::Isometry3f pose = frame.pose->cast<float>();
      const float here = static_cast<float>(frame.index);
      for (const auto& c : *candidates) {
        std::vector<Eigen::Vector3f> world;
        std::vector<float> tolerance;
        for (const auto& p : c.points_camera) {
          world.push_back(pose * p);
          tolerance.push_back(discovery::internal::PlaneTolerance(0.006f, 0.002f, p.z()));
        }
        float best = 0.0f;
        int best_frame = -1;
        for (const WorldPlane& w : world_planes) {
          if (w.frame == here || std::abs(w.frame - here) > 60.0f) continue;
          size_t on = 0;
          for (size_t i = 0; i < world.size(); ++i) {
            on += std::abs(w.normal.dot(world[i]) + w.d) < tolerance[i];
          }
          const float share = static_cast<float>(on) / static_cast<float>(std::max<size_t>(1, c.points_camera.size()));
          if (share > best) {
            best = share;
            best_frame = static_cast<int>(w.frame);
          }
        }
        std::fprintf(stderr, "ONPL\t%llu\t%.3f\t%d\n", static_cast<unsigned long long>(c.id), best, best_frame);
      }
    }
    if (getenv("DIAG_PLANES") != nullptr && !candidates->empty() && frame.pose.has_value()) {
      // Each plane of the frame in the world frame: n . x + d = 0.
      const Eigen::Isometry3f pose = frame.pose->cast<float>();
      for (const auto& pl : candidates->front().support_planes) {
        const Eigen::Vector3f n = pose.linear() * pl.normal;
        std::fprintf(stderr, "WPLANE\t%llu\t%.3f\t%.3f\t%.3f\t%.3f\t%d\t%u\n",
                     static_cast<unsigned long long>(frame.index), n.x(), n.y(), n.z(),
                     pl.d - n.dot(pose.translation()), pl.vertical ? 1 : 0, pl.inliers);
      }
    }
    if (const char* dump = getenv("DIAG_DUMP"); dump != nullptr && std::to_string(frame.index) == dump) {
      // The colour image with each candidate tinted, and the depth, for a look.
      cv::Mat out = frame.color.clone();
      for (size_t k = 0; k < candidates->size(); ++k) {
        const cv::Vec3b tint(60 * (k % 4) + 40, 255 - 50 * (k % 5), 90 * (k % 3));
        for (uint32_t p : (*candidates)[k].pixels) {
          cv::Vec3b& px = out.at<cv::Vec3b>(static_cast<int>(p / out.cols), static_cast<int>(p % out.cols));
          px = px / 2 + tint / 2;
        }
      }
      cv::imwrite("/tmp/diag_candidates.png", out);
      if (!candidates->empty()) {
        for (const auto& pl : candidates->front().support_planes) {
          std::fprintf(stderr, "PLANE n=(%.3f %.3f %.3f) d=%.3f vertical=%d inliers=%u\n", pl.normal.x(),
                       pl.normal.y(), pl.normal.z(), pl.d, pl.vertical ? 1 : 0, pl.inliers);
        }
      }
      // The camera-frame point of pixel (row, col) at depth z.
      const CameraIntrinsics& k = (*dataset)->intrinsics();
      auto camera_point = [&](int row, int col, float z) {
        return Eigen::Vector3f(static_cast<float>((col - k.cx) / k.fx) * z,
                               static_cast<float>((row - k.cy) / k.fy) * z, z);
      };
      if (const char* label = getenv("DIAG_LABEL"); label != nullptr && !frame.labels.empty() &&
          !candidates->empty()) {
        // Where the pixels of one ground-truth label lie against each plane: the 10%, 50% and
        // 90% quantiles of their signed distance (m) and their median depth, to stderr.
        const int wanted_label = std::atoi(label);
        std::vector<Eigen::Vector3f> points;
        for (int r = 0; r < frame.labels.rows; ++r) {
          for (int col = 0; col < frame.labels.cols; ++col) {
            const float z = frame.depth.at<float>(r, col);
            if (frame.labels.at<uint16_t>(r, col) != wanted_label || z <= 0.0f) continue;
            points.push_back(camera_point(r, col, z));
          }
        }
        const auto& planes = candidates->front().support_planes;
        for (size_t pl = 0; pl < planes.size() && !points.empty(); ++pl) {
          std::vector<float> h;
          std::vector<float> z;
          for (const auto& p : points) {
            h.push_back(planes[pl].HeightOf(p));
            z.push_back(p.z());
          }
          std::sort(h.begin(), h.end());
          std::sort(z.begin(), z.end());
          std::fprintf(stderr, "LABEL %d plane %zu: %zu pixels, height %.4f / %.4f / %.4f, depth %.3f\n",
                       wanted_label, pl, h.size(), h[h.size() / 10], h[h.size() / 2], h[h.size() * 9 / 10],
                       z[z.size() / 2]);
        }
      }
      const int heightmap_plane = getenv("DIAG_HEIGHTMAP") != nullptr ? std::atoi(getenv("DIAG_HEIGHTMAP")) : -1;
      if (!candidates->empty() && heightmap_plane >= 0 &&
          static_cast<size_t>(heightmap_plane) < candidates->front().support_planes.size()) {
        // Each pixel's signed distance to plane K within 3 cm, blue behind to red in front.
        const auto& pl = candidates->front().support_planes[static_cast<size_t>(heightmap_plane)];
        cv::Mat img(frame.depth.rows, frame.depth.cols, CV_8UC3, cv::Scalar(0, 0, 0));
        for (int r = 0; r < frame.depth.rows; ++r) {
          for (int col = 0; col < frame.depth.cols; ++col) {
            const float z = frame.depth.at<float>(r, col);
            if (z <= 0.0f) continue;
            const float h = pl.HeightOf(camera_point(r, col, z));
            if (std::abs(h) > 0.03f) continue;
            const int v = static_cast<int>(std::clamp((h + 0.03f) / 0.06f * 255.0f, 0.0f, 255.0f));
            img.at<cv::Vec3b>(r, col) = cv::Vec3b(255 - v, 0, v);  // blue behind, red in front
          }
        }
        cv::Mat small;
        cv::blur(img, small, cv::Size(4, 4));
        cv::imwrite("/tmp/diag_height.png", small);
      }
      cv::Mat depth8;
      frame.depth.convertTo(depth8, CV_8U, 60.0);
      cv::imwrite("/tmp/diag_depth.png", depth8);
    }
    for (auto& c : *candidates) {
      if (getenv("DIAG_SUPPORT") != nullptr) {
        // Per candidate and plane of its frame: vertical, 5% / 95% height quantiles, and the
        // share of its points 0-0.5 m above (to stderr), for Θsupport's rules.
        for (size_t k = 0; k < c.support_planes.size(); ++k) {
          std::vector<float> h;
          for (const auto& p : c.points_camera) h.push_back(c.support_planes[k].HeightOf(p));
          if (h.empty()) continue;
          std::sort(h.begin(), h.end());
          const size_t inside = static_cast<size_t>(std::count_if(
              h.begin(), h.end(), [](float v) { return v >= -0.02f && v <= 0.5f; }));
          std::fprintf(stderr, "SUP\t%llu\t%llu\t%zu\t%d\t%.3f\t%.3f\t%.3f\n",
                       static_cast<unsigned long long>(frame.index), static_cast<unsigned long long>(c.id), k,
                       c.support_planes[k].vertical ? 1 : 0, h[h.size() / 20], h[h.size() - 1 - h.size() / 20],
                       static_cast<double>(inside) / static_cast<double>(h.size()));
        }
      }
      discovery::ComputeFeatures(c, discovery::FeatureOptions::Local());
      std::map<uint32_t, size_t> count;
      // Without labels (e.g. 7-Scenes) every candidate lies on label 0 with share 0.
      for (uint32_t p : frame.labels.empty() ? std::vector<uint32_t>{} : c.pixels) {
        ++count[frame.labels.at<uint16_t>(static_cast<int>(p / frame.labels.cols),
                                          static_cast<int>(p % frame.labels.cols))];
      }
      uint32_t top = 0;
      size_t top_n = 0;
      for (const auto& [l, n] : count) {
        if (n > top_n) {
          top = l;
          top_n = n;
        }
      }
      const auto& f = c.features;
      std::printf("%llu\t%llu\t%zu\t%.3f\t%.1f\t%.1f\t%.1f\t%.3f\t%.3f\t%.3f\t%.3f\t%.3f\t%.3f\t%u\t%.3f\t%d\n",
                  static_cast<unsigned long long>(frame.index),
                  static_cast<unsigned long long>(c.id), c.pixels.size(), c.objectness,
                  100 * f.extent[0], 100 * f.extent[1], 100 * f.extent[2], f.shape.linearity,
                  f.shape.planarity, f.shape.scatterness, f.centroid_world.x(),
                  f.centroid_world.y(), f.centroid_world.z(), top,
                  c.pixels.empty() ? 0.0 : static_cast<double>(top_n) / static_cast<double>(c.pixels.size()),
                  top != 0 && in_gt.contains(top) && in_gt[top] ? 1 : 0);
    }
  }
  return 0;
}
