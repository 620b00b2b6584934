"""Process set-up for LIBERO: robosuite's OpenCV viewer stays unimported until used."""

import subprocess
import sys

CODE = """
import sys
from glovla.sim.libero_setup import setup_libero
setup_libero()
import libero.libero.envs  # robosuite and LIBERO as a build imports them
print("CV2_AFTER_IMPORT", "cv2" in sys.modules)
from robosuite.utils import OpenCVRenderer
real = sys.modules["robosuite.utils.opencv_renderer"].real_viewer()
print("REAL", real.__name__, real.__module__, "render" in vars(real))
print("CV2_AFTER_USE", "cv2" in sys.modules)
"""


def test_opencv_is_imported_only_when_its_viewer_is_used():
    out = subprocess.run([sys.executable, "-c", CODE], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    lines = dict(line.split(" ", 1) for line in out.stdout.splitlines() if " " in line)
    assert lines["CV2_AFTER_IMPORT"] == "False"
    assert lines["REAL"] == "OpenCVRenderer robosuite.utils.opencv_renderer_real True"
    assert lines["CV2_AFTER_USE"] == "True"
