"""Shared helpers of the Python tests: paths of this build and a runner for the C++ tools."""
import json
import os
import subprocess

import gaitsynth  # noqa: F401  (the module under test; PYTHONPATH is set by ctest)

SOURCE_DIR = os.environ.get("GAITSYNTH_SOURCE_DIR", os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..")))
BINARY_DIR = os.environ.get("GAITSYNTH_BINARY_DIR", os.path.join(SOURCE_DIR, "build"))
TOOL = os.environ.get("GAITSYNTH_TOOL", os.path.join(BINARY_DIR, "gaitsynth"))
TRAIN_TOOL = os.environ.get("GAITSYNTH_TRAIN_TOOL", os.path.join(BINARY_DIR, "gaitsynth-train"))
CONFIG = os.path.join(SOURCE_DIR, "artifacts", "config", "comanplus.pbtxt")
MODEL = os.path.join(SOURCE_DIR, "artifacts", "swing_kmp.pb")
SCENARIO_DIR = os.path.join(SOURCE_DIR, "artifacts", "scenarios")
SUBJECT_08 = os.path.join(SOURCE_DIR, "datasets", "cmu", "08")


def have_subject_08():
    return os.path.isdir(SUBJECT_08) and any(f.endswith(".amc") for f in os.listdir(SUBJECT_08))


def run_tool(args, tool=None, check=True):
    """Runs a C++ tool from the source dir; returns the CompletedProcess (text)."""
    proc = subprocess.run([tool or TOOL] + list(args), cwd=SOURCE_DIR, capture_output=True, text=True, timeout=300)
    if check and proc.returncode != 0:
        raise AssertionError("%s %s failed (%d): %s" % (tool or TOOL, " ".join(args), proc.returncode, proc.stderr))
    return proc


def run_tool_json(args, tool=None):
    return json.loads(run_tool(args, tool).stdout)
