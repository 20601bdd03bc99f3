"""The RGB-D sensor: its intrinsics, mount and noise, and the light its RGB image is rendered in."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SensorParams:
    """A Kinect v1-like structured-light RGB-D sensor.

    Intrinsics: 640x480, f about 525-580 px (Kinect v1 factory calibration; the
    widely used ROS default is fx = fy = 525, cx = 319.5, cy = 239.5).
    Axial noise sigma(z) = 1.2 mm + 1.9 mm/m^2 (z - 0.4 m)^2, plus the grazing-angle
    term 0.1 mm/sqrt(m) / sqrt(z) * theta^2 / (pi/2 - theta)^2; lateral noise
    sigma_L = 0.8 px + 0.035 px * theta / (pi/2 - theta) (Nguyen, Izadi, Lovell,
    "Modeling Kinect Sensor Noise for Improved 3D Reconstruction and Tracking", 3DIMPVT 2012).
    Disparity is quantized to 1/8 px with baseline 7.5 cm (Khoshelham, Elberink,
    "Accuracy and Resolution of Kinect Depth Data", Sensors 2012).
    """

    width: int = 640
    height: int = 480
    fx: float = 525.0
    fy: float = 525.0
    cx: float = 319.5
    cy: float = 239.5
    near: float = 0.1  # render clip planes, metres
    far: float = 4.0
    min_range: float = 0.4  # Kinect v1 reads nothing nearer than about 0.4-0.5 m
    max_range: float = 4.0
    baseline: float = 0.075  # projector-to-IR-camera distance
    disparity_step_px: float = 1.0 / 8.0
    axial_sigma_a: float = 0.0012  # m
    axial_sigma_b: float = 0.0019  # m per m^2
    axial_sigma_z0: float = 0.4  # m
    axial_angle_coeff: float = 0.0001  # m * sqrt(m)
    lateral_sigma_px: float = 0.8
    lateral_angle_coeff_px: float = 0.035
    grazing_dropout_deg: float = 78.0  # beyond this incidence the pattern is lost
    edge_jump: float = 0.02  # m: a depth step this large is a depth edge
    edge_band_px: int = 1  # half-width of the band around a depth edge that may drop out
    edge_dropout_prob: float = 0.5  # chance of losing a pixel in that band (Kinect v1 loses edges
    # to projector shadow and pattern break-up, Khoshelham 2012)
    # Mount: looking down at the table from the robot's side, like the paper's head/torso sensor.
    eye_W: tuple[float, float, float] = (0.30, 0.0, 1.35)
    target_W: tuple[float, float, float] = (0.72, 0.0, 0.75)


@dataclass(frozen=True)
class LightParams:
    """Lighting of the rendered RGB image (pybullet's TinyRenderer model)."""

    direction: tuple[float, float, float] = (0.4, -0.3, 1.0)  # towards the light, in W
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)
    distance: float = 2.0
    ambient: float = 0.55
    diffuse: float = 0.45
    specular: float = 0.0  # TinyRenderer adds it as a constant per face, not as a highlight: matte
    shadow: bool = False  # TinyRenderer's shadow map streaks large planes and costs +50% time


SENSOR = SensorParams()
LIGHT = LightParams()
