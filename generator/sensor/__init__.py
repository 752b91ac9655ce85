"""SR300 sensor simulation: the depth model (`sr300`), the colour camera and registration (`color`);
and recordings of real RealSense sensors (`realsense_bag`: .bag files, imported on use).

The calibration it simulates (intrinsics, extrinsic, depth range) is part of the data contract:
`generator.dataset.calibration`.
"""

from generator.sensor.color import ColorCameraConfig, color_camera_view, register_to_depth
from generator.sensor.sr300 import (
    SR300Config,
    axial_sigma,
    native_to_mm,
    projector_shadow,
    projector_shadow_zbuffer,
    quantize_native,
    simulate_depth,
)

__all__ = [
    "ColorCameraConfig",
    "SR300Config",
    "axial_sigma",
    "native_to_mm",
    "projector_shadow",
    "projector_shadow_zbuffer",
    "quantize_native",
    "register_to_depth",
    "simulate_depth",
    "color_camera_view",
]
