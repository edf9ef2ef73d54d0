// `lrod eval --gt DATASET --data-dir DIR [--json] [--plot FILE]`: the paper's evaluation
// (§VII-B) of a run's stored results against a dataset's ground truth (docs/FORMATS.md).

#include <cstdio>
#include <iostream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "client/cli.h"
#include "coordinator/store_layout.h"
#include "common/progress.h"
#include "common/status_macros.h"
#include "dataset/open_dataset.h"
#include "eval/evaluate.h"
#include "eval/pr_plot.h"
#include "results/results.h"

namespace lrod::cli {
namespace {

struct EvalFlags {
  std::string gt;
  std::string data_dir;
  bool json = false;
  std::string plot;
  uint64_t job = 0;
  eval::EvalOptions options;
};

absl::Status RunEval(const EvalFlags& flags) {
  LROD_RETURN_IF_ERROR(flags.options.Validate());
  LROD_ASSIGN_OR_RETURN(const results::RunResults run,
                        coordinator::ReadDataDir(flags.data_dir, /*load_clouds=*/false, flags.job));
  LROD_ASSIGN_OR_RETURN(std::unique_ptr<Dataset> dataset, OpenDataset(flags.gt));

  // Progress on a terminal only (ProgressLine is quiet otherwise), on stderr: --json stays clean.
  ProgressLine line;
  eval::ProgressFn progress;
  if (line.enabled()) {
    progress = [&line](size_t done, std::optional<size_t> total) {
      line.Update(done, total ? std::optional<uint64_t>(*total) : std::nullopt,
                  absl::StrCat("evaluating: frame ", done));
    };
  }
  absl::StatusOr<eval::EvalReport> report = eval::Evaluate(*dataset, run, flags.options, progress);
  line.Finish();
  if (!report.ok()) return report.status();

  if (!flags.plot.empty()) {
    eval::PlotOptions plot;
    plot.subtitle = run.run.dataset.empty() ? flags.gt : run.run.dataset;
    LROD_RETURN_IF_ERROR(eval::WritePrPlot(report->pr_curve, flags.plot, plot));
  }
  if (flags.json) {
    nlohmann::json out = report->ToJson();
    out["dataset"] = flags.gt;
    out["data_dir"] = flags.data_dir;
    if (!flags.plot.empty()) out["plot"] = flags.plot;
    std::cout << out.dump(2) << "\n";
    return absl::OkStatus();
  }
  std::cout << "ground truth: " << dataset->description() << "\n"
            << "results:      " << flags.data_dir << " (" << run.objects.size() << " objects, "
            << run.frames.size() << " kept frames; constraints "
            << (run.run.constraints.empty() ? "?" : run.run.constraints) << ")\n\n"
            << report->Summary();
  if (!flags.plot.empty()) std::cout << "\nP-R plot written to " << flags.plot << "\n";
  return absl::OkStatus();
}

}  // namespace

void AddEvalCommand(CLI::App& app) {
  auto flags = std::make_shared<EvalFlags>();
  CLI::App* eval = app.add_subcommand(
      "eval",
      "Evaluate a run's discovered objects against a dataset's ground truth, as the HerbDisc\n"
      "paper does (section VII-B): candidate, group and 3D purity; correct / valid / invalid\n"
      "models; precision, recall and the P-R curve over the minimum cluster size; average F1;\n"
      "which ground-truth objects were found, split, merged or missed. Definitions: docs/FORMATS.md.");
  eval->add_option("--gt", flags->gt,
                   "The dataset with ground truth the run read: a path (TUM layout with labels/ and "
                   "objects.json, ...) or a URI such as sim:kitchen?minutes=2&seed=3")
      ->required()
      ->type_name("DATASET");
  eval->add_option("--data-dir", flags->data_dir,
                   "The store of `lrod run` / lrod-coordinator (its latest finished job, or --job), or a "
                   "results folder written by --export (catalog.json, candidates.jsonl, objects/)")
      ->required()
      ->type_name("DIR");
  eval->add_option("--job", flags->job, "Which job of the store to evaluate (default: the latest finished)");
  eval->add_flag("--json", flags->json, "Print the report as one JSON object");
  eval->add_option("--plot", flags->plot, "Write the P-R curve to FILE (.svg or .png)")
      ->type_name("FILE");
  eval->add_option("--voxel-size", flags->options.voxel_size,
                   "Voxel edge in metres for measuring surfaces (3D purity)")
      ->capture_default_str();
  eval->add_option("--min-visible-pixels", flags->options.min_visible_pixels,
                   "Pixels an object must show in some frame to count as a ground-truth object")
      ->capture_default_str();
  eval->add_option("--coverage-tolerance", flags->options.coverage_tolerance_voxels,
                   "Voxels of slack when matching a model's surface to the visible surface "
                   "near the camera (absorbs depth noise; 0 = exact)")
      ->capture_default_str();
  eval->add_option("--depth-noise-base", flags->options.depth_noise_base,
                   "Sensor depth noise sigma(z) = BASE + PER_M2 * z^2 metres: a visible voxel seen "
                   "only from depth z gets ceil(3 sigma / voxel) voxels of slack, up to "
                   "--max-coverage-tolerance (0 and 0 = the fixed tolerance)")
      ->capture_default_str();
  eval->add_option("--depth-noise-per-m2", flags->options.depth_noise_per_m2,
                   "See --depth-noise-base (Kinect v1 about 0.0015)")
      ->capture_default_str();
  eval->add_option("--max-coverage-tolerance", flags->options.max_coverage_tolerance_voxels,
                   "Largest slack in voxels that depth noise may give a visible voxel")
      ->capture_default_str();
  eval->add_flag("--allow-missing-pose", flags->options.allow_missing_pose,
                 "Take frames without a ground-truth pose at the world origin (single views)");
  OnRun(eval, [flags]() { return RunEval(*flags); });
}

}  // namespace lrod::cli
