"""Loading and inspecting KMP artifacts from Python (gaitsynth.load_model, KmpModel)."""
import hashlib
import os
import tempfile
import unittest

import numpy as np

import gaitsynth as gs
from gaitsynth_testing import MODEL, SOURCE_DIR, run_tool_json


class ArtifactTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = gs.load_model(MODEL)

    def test_shipped_model_reference_is_well_formed(self):
        m = self.model
        n, d = m.num_points, m.output_dim
        self.assertEqual(n, 100)
        self.assertEqual(d, 6)
        self.assertEqual(m.phase.shape, (n,))
        self.assertEqual(m.mean.shape, (n, d))
        self.assertEqual(m.covariance.shape, (n, d, d))
        self.assertTrue(np.all(np.diff(m.phase) > 0))
        self.assertGreaterEqual(m.phase[0], 0.0)
        self.assertLessEqual(m.phase[-1], 1.0)
        # symmetric positive definite covariances, as the loader promises
        np.testing.assert_array_equal(m.covariance, np.transpose(m.covariance, (0, 2, 1)))
        self.assertGreater(np.linalg.eigvalsh(m.covariance).min(), 0.0)
        # left-foot convention: the swing foot is left of the support foot (y > 0), apex above the ground
        self.assertTrue(np.all(m.mean[:, 1] > 0.0))
        self.assertGreater(m.mean[:, 2].max(), 0.03)

    def test_reference_matches_the_inspect_tool(self):
        # the tool goes protobuf -> JSON, Python goes protobuf -> plain structs -> NumPy
        js = run_tool_json(["inspect", MODEL, "--json"])
        ref = js["reference"]
        d = self.model.output_dim
        np.testing.assert_array_equal(np.array(ref["phase"]), self.model.phase)
        np.testing.assert_array_equal(np.array(ref["mean"]).reshape(-1, d), self.model.mean)
        np.testing.assert_array_equal(np.array(ref["covariance"]).reshape(-1, d, d), self.model.covariance)
        self.assertEqual(len(js["gmm"]["priors"]), len(self.model.gmm["priors"]))
        self.assertAlmostEqual(sum(self.model.gmm["priors"]), 1.0, places=12)
        self.assertEqual(js["provenance"]["tool"], self.model.provenance["tool"])

    def test_provenance_records_the_training_files_and_options(self):
        p = self.model.provenance
        self.assertGreater(len(p["sources"]), 0)
        self.assertEqual(p["demonstrations"], 5)  # Sec. V: 5 demonstrations of subject 08
        self.assertEqual(p["options"]["max_demonstrations"], 5)
        checked = 0
        for s in p["sources"]:
            self.assertRegex(s["sha256"], "^[0-9a-f]{64}$")
            path = s["path"] if os.path.isabs(s["path"]) else os.path.join(SOURCE_DIR, s["path"])
            if os.path.exists(path):  # the CMU data is fetched, not committed
                with open(path, "rb") as f:
                    self.assertEqual(hashlib.sha256(f.read()).hexdigest(), s["sha256"], path)
                checked += 1
        self.assertEqual(sum(s["swings_used"] for s in p["sources"]), p["demonstrations"])
        if os.path.isdir(os.path.join(SOURCE_DIR, "datasets", "cmu", "08")):
            self.assertEqual(checked, len(p["sources"]))

    def test_serialize_round_trips_bit_for_bit(self):
        data = self.model.serialize()
        again = gs.parse_model(data, "round trip")
        np.testing.assert_array_equal(again.mean, self.model.mean)
        self.assertEqual(again.serialize(), data)
        with open(MODEL, "rb") as f:
            self.assertEqual(f.read(), data)

    def test_truncated_artifact_raises_error_naming_the_file(self):
        data = self.model.serialize()
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "truncated.pb")
            with open(path, "wb") as f:
                f.write(data[: len(data) // 2])
            with self.assertRaises(gs.Error) as cm:
                gs.load_model(path)
            self.assertIn("truncated.pb", str(cm.exception))
            self.assertIsInstance(cm.exception, RuntimeError)
        with self.assertRaises(gs.Error):
            gs.load_model(os.path.join(SOURCE_DIR, "no_such_model.pb"))

    def test_save_writes_a_loadable_artifact(self):
        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "copy.pb")
            self.model.save(path)
            np.testing.assert_array_equal(gs.load_model(path).covariance, self.model.covariance)

    def test_default_paths_point_at_the_shipped_files(self):
        # in the build tree: the source tree's artifacts/ (installed: <prefix>/share/gaitsynth)
        self.assertEqual(os.path.realpath(gs.default_model_path()), os.path.realpath(MODEL))
        self.assertEqual(gs.load_planner_config(gs.default_config_path()).robot_name, "COMAN+")

    def test_synthetic_model_is_deterministic(self):
        a, b = gs.synthetic_model(), gs.synthetic_model()
        self.assertEqual(a.serialize(), b.serialize())
        # smoothstep from x = -0.1 to +0.1 m on the line y = 0.206 m (sim/synthetic_swing_model.h)
        self.assertAlmostEqual(a.mean[0, 0], -0.1, places=9)
        self.assertAlmostEqual(a.mean[-1, 0], 0.1, places=9)
        np.testing.assert_allclose(a.mean[:, 1], 0.206, atol=1e-12)


if __name__ == "__main__":
    unittest.main()
