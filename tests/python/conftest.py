import os
import sys

import pytest

SOURCE = os.environ.get("MATFIT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
SCENES = os.path.join(SOURCE, "scenes")
MATFIT = os.environ.get("MATFIT_BINARY", os.path.join(SOURCE, "build", "matfit"))


@pytest.fixture
def sphere_scene():
    # A small scene as a dict: fast fits.
    return {"camera": {"type": "perspective", "eye": [0, 0, 4], "look_at": [0, 0, 0], "fov_y_deg": 35,
                       "width": 48, "height": 40},
            "lights": [{"type": "point", "position": [3, 3, 4], "intensity": [14, 14, 14]},
                       {"type": "directional", "direction": [1, 0, -1], "irradiance": [0.4, 0.4, 0.4]}],
            "shapes": [{"type": "sphere", "center": [0, 0, 0], "radius": 1}]}
