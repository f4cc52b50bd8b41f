"""Render scene.xml at the 'home' keyframe to assets/scene.png (a development tool).

Usage (no GPU needed; Debian package libosmesa6):

    MUJOCO_GL=osmesa python baxter_assets/tools/render.py
"""

from pathlib import Path

import mujoco
from PIL import Image

ASSETS = Path(__file__).resolve().parents[1]


def main() -> None:
    model = mujoco.MjModel.from_xml_path(str(ASSETS / "scene.xml"))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    renderer = mujoco.Renderer(model, height=720, width=960)
    renderer.update_scene(data, camera="front")
    Image.fromarray(renderer.render()).save(ASSETS / "assets" / "scene.png")
    renderer.close()


if __name__ == "__main__":
    main()
