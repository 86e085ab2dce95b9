"""Training from a folder of ASF/AMC files from Python (gaitsynth.train), cross-checked with gaitsynth-train."""
import hashlib
import os
import tempfile
import unittest

import numpy as np

import gaitsynth as gs
from gaitsynth_testing import SUBJECT_08, TRAIN_TOOL, have_subject_08, run_tool


@unittest.skipUnless(have_subject_08(), "CMU subject 08 not fetched (datasets/fetch_cmu.sh 08)")
class TrainTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.result = gs.train([SUBJECT_08])

    def test_subject_08_gives_five_aligned_left_foot_demonstrations(self):
        r = self.result
        self.assertEqual(len(r.demonstrations), 5)  # Sec. V: 5 demonstrations of subject 08
        self.assertEqual(r.total_swings, 13)         # README: 13 swings (4 + 4 + 5)
        for d in r.demonstrations:
            self.assertAlmostEqual(d["phase"][0], 0.0)
            self.assertAlmostEqual(d["phase"][-1], 1.0)
            self.assertEqual(d["position"].shape, (len(d["phase"]), 3))
            self.assertEqual(d["velocity"].shape, d["position"].shape)
            # scaled to the robot's nominal step: x from -0.1 to +0.1 m, left of the support foot
            self.assertAlmostEqual(d["position"][0, 0], -0.1, delta=0.03)
            self.assertAlmostEqual(d["position"][-1, 0], 0.1, delta=0.03)
            self.assertGreater(d["position"][len(d["phase"]) // 2, 1], 0.1)
            self.assertTrue(0.3 < d["duration_s"] < 0.5)
        m = r.model
        self.assertEqual(m.num_points, 100)
        self.assertEqual(m.provenance["demonstrations"], 5)
        for t in r.trials:
            with open(t["file"], "rb") as f:
                self.assertEqual(hashlib.sha256(f.read()).hexdigest(), t["sha256"])
        self.assertIn("\"demonstrations\"", r.report_json())

    def test_same_model_as_the_command_line_trainer(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "cli.pb")
            run_tool(["--data", SUBJECT_08, "--out", path], tool=TRAIN_TOOL)
            cli = gs.load_model(path)
        # deterministic pipeline (seeded EM, any thread count): equal to the last bit
        np.testing.assert_array_equal(cli.phase, self.result.model.phase)
        np.testing.assert_array_equal(cli.mean, self.result.model.mean)
        np.testing.assert_array_equal(cli.covariance, self.result.model.covariance)
        np.testing.assert_array_equal(cli.gmm["priors"], self.result.model.gmm["priors"])

    def test_output_is_written_and_options_are_applied(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "py.pb")
            r = gs.train([SUBJECT_08], components=3, max_demonstrations=0, reference_points=50, output=path)
            saved = gs.load_model(path)
        self.assertEqual(len(saved.gmm["priors"]), 3)
        self.assertEqual(saved.num_points, 50)
        self.assertEqual(len(r.demonstrations), 13)
        np.testing.assert_array_equal(saved.mean, r.model.mean)

    def test_bad_input_raises_error_naming_the_file(self):
        with tempfile.TemporaryDirectory() as tmp:
            with open(os.path.join(tmp, "broken.asf"), "w") as f:
                f.write(":version 1.10\n:name broken\n:units\n  mass 1.0\n  length x\n")
            with open(os.path.join(tmp, "broken_01.amc"), "w") as f:
                f.write(":FULLY-SPECIFIED\n:DEGREES\n")
            with self.assertRaises(gs.Error) as cm:
                gs.train([tmp])
            self.assertIn("broken.asf", str(cm.exception))
            with self.assertRaises(gs.Error):
                gs.train([os.path.join(tmp, "missing_folder")])


if __name__ == "__main__":
    unittest.main()
