import warnings

import pytest

from twin.scene import SceneWarning


@pytest.fixture(autouse=True)
def _quiet_scene_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SceneWarning)
        yield
