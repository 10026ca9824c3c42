"""The camera of a pass: view and projection matrices from a scene camera and the output's aspect."""

from __future__ import annotations

import numpy as np

from ..renderlist import CameraData
from ..schema import models as m
from . import transforms as tf


def camera_data(cam: m.Camera, width: int, height: int) -> CameraData:
    if cam.position is None:      # a rig or frame places it before a camera is compiled
        raise ValueError("camera without a position: its rig or frame was not applied")
    aspect = width / height
    view = tf.look_at(cam.position, cam.target, cam.up)
    if cam.type == "perspective":
        proj = tf.perspective(cam.fov, aspect, cam.near, cam.far)
    else:
        proj = tf.orthographic(cam.ortho_height, aspect, cam.near, cam.far)
    return CameraData(view=view.astype(np.float32), projection=proj.astype(np.float32),
                      eye=(float(cam.position[0]), float(cam.position[1]), float(cam.position[2])))
