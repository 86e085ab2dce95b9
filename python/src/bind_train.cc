// The offline trainer (train/trainer/trainer.h): ASF/AMC folder -> swing KMP model.
#include <iostream>
#include <optional>

#include "bindings.h"
#include "gaitsynth/artifact/kmp_artifact.h"
#include "gaitsynth/core/sha256.h"
#include "gaitsynth/train/trainer/trainer.h"

namespace gaitsynth::python {

void BindTrain(py::module_& m) {
  using train::TrainerResult;

  py::class_<TrainerResult>(m, "TrainResult", "What Train() produced: the model, the trials, the demonstrations.")
      .def_readonly("model", &TrainerResult::model)
      .def_readonly("total_swings", &TrainerResult::total_swings)
      .def_readonly("seconds", &TrainerResult::seconds)
      .def_property_readonly("trials",
                             [](const TrainerResult& r) {
                               py::list out;
                               for (const train::TrialSummary& t : r.trials) {
                                 py::dict d;
                                 d["file"] = t.file;
                                 d["sha256"] = t.sha256;
                                 d["frames"] = t.frames;
                                 d["swings_left"] = t.swings_left;
                                 d["swings_right"] = t.swings_right;
                                 d["swings_used"] = t.swings_used;
                                 d["swing_durations_s"] = ToArray(t.swing_durations_s);
                                 out.append(d);
                               }
                               return out;
                             })
      .def_property_readonly(
          "demonstrations",
          [](const TrainerResult& r) {
            py::list out;
            for (const train::SwingDemonstration& demo : r.demonstrations) {
              py::dict d;
              d["source"] = demo.source;
              d["swing_foot"] = std::string(1, demo.swing_foot);
              d["start_frame"] = demo.start_frame;
              d["end_frame"] = demo.end_frame;
              d["duration_s"] = demo.duration_s;
              d["phase"] = ToArray(demo.phase);
              d["position"] = Stack(demo.position);
              d["velocity"] = Stack(demo.velocity);
              out.append(d);
            }
            return out;
          },
          "The aligned demonstrations the GMM was fitted on: dicts with phase (n), position (n x 3, m), velocity\n"
          "(n x 3, d/dphase), support-foot frame, left-foot convention.")
      .def(
          "report_json",
          [](const TrainerResult& r) { return train::TrainReportJson(r, Sha256Hex(SerializeKmpModel(r.model))); },
          "The training report of `gaitsynth-train --report`.");

  m.def(
      "train",
      [](const std::vector<std::string>& inputs, int max_demonstrations, std::uint64_t seed, int components,
         int reference_points, bool spatial_scaling, int threads, std::optional<std::string> output, bool verbose) {
        train::TrainerOptions options;
        options.inputs = inputs;
        options.max_demonstrations = max_demonstrations;
        options.seed = seed;
        options.gmm.components = components;
        options.reference_points = reference_points;
        options.alignment.spatial_scaling = spatial_scaling;
        options.gmm.threads = threads;
        if (output) options.output = *output;
        py::gil_scoped_release release;
        TrainerResult result = train::Train(options, verbose ? &std::cerr : nullptr);
        if (output) SaveKmpModel(result.model, *output);
        return result;
      },
      py::arg("inputs"), py::arg("max_demonstrations") = 5, py::arg("seed") = 1, py::arg("components") = 0,
      py::arg("reference_points") = 100, py::arg("spatial_scaling") = true, py::arg("threads") = 1,
      py::arg("output") = py::none(), py::arg("verbose") = false,
      "Trains the swing KMP from ASF/AMC motion capture (the pipeline of gaitsynth-train, same defaults):\n"
      "inputs = [folder with one .asf and its .amc trials] or explicit .asf/.amc files; components 0 = by BIC;\n"
      "max_demonstrations 0 = all swings. With output, the artifact is also written there. Raises gaitsynth.Error.");
}

}  // namespace gaitsynth::python
