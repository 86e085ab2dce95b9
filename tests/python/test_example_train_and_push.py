"""python/examples/train_and_push.py runs end to end and writes a real plot."""
import os
import subprocess
import sys
import unittest

from gaitsynth_testing import BINARY_DIR, SOURCE_DIR, have_subject_08

EXAMPLE = os.path.join(SOURCE_DIR, "python", "examples", "train_and_push.py")


@unittest.skipUnless(have_subject_08(), "CMU subject 08 not fetched (datasets/fetch_cmu.sh 08)")
class ExampleTest(unittest.TestCase):
    def test_trains_pushes_and_plots_a_png(self):
        out = os.path.join(BINARY_DIR, "python", "train_and_push.png")
        if os.path.exists(out):
            os.remove(out)
        proc = subprocess.run([sys.executable, EXAMPLE, "--out", out], capture_output=True, text=True, timeout=300,
                              env=dict(os.environ, MPLBACKEND="Agg"))
        self.assertEqual(proc.returncode, 0, proc.stdout + proc.stderr)
        self.assertIn("recovered", proc.stdout)
        self.assertIn("trained on 5 of 13 swings", proc.stdout)
        with open(out, "rb") as f:
            data = f.read()
        self.assertEqual(data[:8], b"\x89PNG\r\n\x1a\n")
        self.assertGreater(len(data), 30000)  # four panels of curves; an empty 1200x800 figure is ~5 kB
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.image as mpimg
        img = mpimg.imread(out)
        self.assertEqual(img.shape[:2], (800, 1200))
        # not blank: many distinct colours
        self.assertGreater(len({tuple(px) for px in img[::7, ::7, :3].reshape(-1, 3).round(2).tolist()}), 50)


if __name__ == "__main__":
    unittest.main()
