"""Depth sensor models: what a Kinect v1 or a SwissRanger makes of a perfect depth image.

Kinect v1 (structured light)
    Axial noise sigma(z) = 1.43e-3 z^2 m (Khoshelham & Elberink 2012), half of its variance
    correlated over neighbouring pixels (the matching window); depth is computed from a
    disparity measured in 1/8 pixel at the sensor's native focal length (580 px) over a 7.5 cm
    baseline, so the depth step grows as z^2 / (8 f b). The noise is added before quantisation
    with its variance reduced by the quantisation's own (step^2 / 12), so the total spread of a
    measurement matches sigma(z). The projector sits 7.5 cm to the camera's +x: surfaces it
    cannot light (the band beside an object's edge) read 0. Pixels along depth edges drop out at
    random (most on the far side), as do surfaces seen at a grazing angle (beyond 75 deg from
    the ray) and small speckle blobs; the range is 0.5-8 m.
ToF (SwissRanger SR4000-like)
    176 x 144, 43.6 deg horizontal field of view, Gaussian noise along the ray growing with the
    square of the distance (sigma = 2 mm + 1.5e-3 r^2 m), flying pixels: at a depth edge a
    pixel integrates light from both surfaces and reads a depth in between. No shadow.
Kinect v2 (time of flight, ``kinect-v2``)
    512 x 424, 70 x 60 deg field of view (the data sheet: 70.6 x 60; focal length 365.5 px, the factory calibration's
    usual value), noise along the ray sigma = 1.2 mm + 0.4e-3 r^2 m (about 1.6 mm at 1 m and
    5 mm at 3 m: Fankhauser et al. 2015 report 1.5-5 mm over 0.8-3 m), range 0.5-4.5 m (the
    SDK's). At a depth edge the driver's filter drops most mixed pixels (half of the edge pixels
    read 0) and a third of the rest read a depth in between (flying pixels). No shadow.
RealSense D435 / D455 (active stereo, ``realsense``, ``realsense-d455``)
    The depth image is the left imager's; the right imager sits one baseline (50 mm D435, 95 mm
    D455) to the camera's +x. Disparity d = f b / z at the output resolution's focal length
    (90 deg horizontal field of view over the native 1280 columns: 424 px at 848x480, 384 px at
    640x480), with a subpixel RMS of 0.08 px (half of it correlated over the matching window),
    reported in 1/32 px steps: depth error z^2 * 0.08 / (f b), 14 mm at 2 m for a D435 at
    848x480. Left-right occlusion: background the right imager cannot see reads 0, a band on the
    *left* side of each foreground object (away from the right imager), as is the image's own
    left band (u < d). Edge fattening: background pixels within a few pixels of a nearer
    surface take its depth (the matching window straddles the edge). Nearer than the 126-pixel
    disparity search (0.17 m for a D435 at 848x480) or beyond 10 m: 0. Grazing surfaces and
    small speckles drop out. The SDK's spatial and temporal filters are options
    (:func:`realsense_filters`).
All quantise to millimetres (uint16, 0 = no measurement).
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from ..camera import Intrinsics, kinect_v1_intrinsics
from ..errors import InputError
from . import _kernels

#: Kinect v1: native focal length (px at 640x480), projector baseline (m), disparity subpixel steps.
KINECT_FOCAL_NATIVE = 580.0
KINECT_BASELINE = 0.075
KINECT_SUBPIXEL = 8.0
KINECT_SIGMA_COEF = 1.43e-3  # m per m^2
KINECT_RANGE = (0.5, 8.0)
#: Grazing surfaces: dropout from |cos| 0.26 (75 deg), rising to 0.85 at |cos| 0.07 (86 deg).
KINECT_GRAZING = (0.26, 0.07, 0.85)

#: RealSense D4xx: baseline (m) per model; horizontal field of view over the native 1280x800
#: imager (Intel's subpixel white paper: 90 deg for the D435; the data sheets give 87 +-3 deg);
#: subpixel RMS (px), disparity steps per px, disparity search range (px), far limit (m).
REALSENSE_BASELINE = {"d435": 0.050, "d455": 0.095}
REALSENSE_HFOV_DEG = 90.0
REALSENSE_NATIVE = (1280, 800)
REALSENSE_SUBPIXEL_RMS = 0.08
REALSENSE_SUBPIXEL_STEPS = 32.0
REALSENSE_DISPARITIES = 126.0
REALSENSE_Z_MAX = 10.0
#: The depth modes of a D435/D455 (16:9 ones scale the native 1280 columns, 640x480 its 800 rows).
REALSENSE_MODES = ((848, 480), (640, 480), (1280, 720), (640, 360), (480, 270), (424, 240))
#: Grazing surfaces: dropout from |cos| 0.2 (78 deg), rising to 0.7 at |cos| 0.07.
REALSENSE_GRAZING = (0.2, 0.07, 0.7)
#: The SDK's filter defaults: spatial (alpha, delta in 1/32 px of disparity, iterations), temporal
#: (alpha, delta, valid in at least k of the last n frames to keep a hole filled).
REALSENSE_SPATIAL = (0.5, 20.0, 2)
REALSENSE_TEMPORAL = (0.4, 20.0, (2, 4))

TOF_HFOV_DEG = 43.6
TOF_SIGMA = (2e-3, 1.5e-3)  # sigma = a + b r^2, metres
TOF_RANGE = (0.3, 10.0)

#: Kinect v2: image size, focal length (px), noise sigma = a + b r^2 (m), range (m).
KINECT_V2_SIZE = (512, 424)
KINECT_V2_FOCAL = 365.5
KINECT_V2_SIGMA = (1.2e-3, 0.4e-3)
KINECT_V2_RANGE = (0.5, 4.5)


@dataclass(frozen=True)
class SensorModel:
    """A sensor: its name, image size and intrinsics.

    Attributes
    ----------
    name : "kinect", "tof", "kinect-v2" or "realsense"
    width, height : int, pixels
    intrinsics : Intrinsics
    edge_dropout : float, probability that a pixel behind a depth edge reads 0 (Kinect; less in
        front of it)
    speckle_rate : float, per-pixel rate of speckle hole seeds (Kinect)
    flying_rate : float, probability that an edge pixel mixes both depths (ToF)
    baseline_m : float, RealSense: the right imager's offset along +x, metres
    model : str, RealSense: "d435" or "d455"
    tof_sigma : (a, b), time of flight: noise sigma = a + b r^2 along the ray, metres
    depth_range : (near, far), metres: what the sensor measures
    tof_edge_dropout : float, time of flight: probability that an edge pixel reads 0 (the
        driver's filter of mixed pixels; the rest may fly, ``flying_rate``)
    """

    name: str
    width: int
    height: int
    intrinsics: Intrinsics
    edge_dropout: float = 0.5
    speckle_rate: float = 4e-4
    flying_rate: float = 0.8
    baseline_m: float = 0.0
    model: str = ""
    tof_sigma: tuple = TOF_SIGMA
    depth_range: tuple = TOF_RANGE
    tof_edge_dropout: float = 0.0

    @property
    def has_shadow(self) -> bool:
        """The sensor has a second viewpoint (Kinect's projector, RealSense's right imager)."""
        return self.name in ("kinect", "realsense")

    @property
    def shadow_baseline_m(self) -> float:
        """How far along +x the second viewpoint sits, metres."""
        return KINECT_BASELINE if self.name == "kinect" else self.baseline_m


def make_sensor(name: str = "kinect", resolution: tuple[int, int] | None = None) -> SensorModel:
    """A sensor model by name, at a resolution ``(width, height)``.

    Kinect: 640x480 or 320x240 (any 4:3 size accepted). ToF: 176x144 by default, other sizes
    keep its field of view. RealSense (``realsense`` = ``realsense-d435``, ``realsense-d455``):
    848x480 by default or another mode of :data:`REALSENSE_MODES`.

    Raises
    ------
    InputError
        For an unknown sensor or an unusable resolution.
    """
    if name == "kinect":
        w, h = resolution or (640, 480)
        if w < 16 or h < 12 or w * 3 != h * 4:
            raise InputError("--resolution", f"{w}x{h} for kinect, expected a 4:3 size such as 640x480 or 320x240")
        return SensorModel("kinect", w, h, kinect_v1_intrinsics(w, h))
    if name == "tof":
        w, h = resolution or (176, 144)
        if w < 16 or h < 12:
            raise InputError("--resolution", f"{w}x{h} for tof, expected at least 16x12 such as 176x144")
        f = (w / 2) / np.tan(np.deg2rad(TOF_HFOV_DEG / 2))
        return SensorModel("tof", w, h, Intrinsics(f, f, (w - 1) / 2, (h - 1) / 2))
    if name == "kinect-v2":
        w, h = resolution or KINECT_V2_SIZE
        if w < 16 or h < 12:
            raise InputError("--resolution", f"{w}x{h} for kinect-v2, expected at least 16x12 such as 512x424")
        f = KINECT_V2_FOCAL * w / KINECT_V2_SIZE[0]
        return SensorModel("kinect-v2", w, h, Intrinsics(f, f, (w - 1) / 2, (h - 1) / 2), flying_rate=0.33,
                           tof_sigma=KINECT_V2_SIGMA, depth_range=KINECT_V2_RANGE, tof_edge_dropout=0.5)  # fmt: skip
    if name in ("realsense", "realsense-d435", "realsense-d455"):
        model = "d455" if name.endswith("d455") else "d435"
        w, h = resolution or (848, 480)
        if (w, h) not in REALSENSE_MODES:
            modes = ", ".join(f"{a}x{b}" for a, b in REALSENSE_MODES)
            raise InputError("--resolution", f"{w}x{h} for realsense, expected a D4xx depth mode: {modes}")
        f = (REALSENSE_NATIVE[0] / 2) / np.tan(np.deg2rad(REALSENSE_HFOV_DEG / 2))
        f = float(f * (w / REALSENSE_NATIVE[0] if w > 1.6 * h else h / REALSENSE_NATIVE[1]))
        return SensorModel("realsense", w, h, Intrinsics(f, f, (w - 1) / 2, (h - 1) / 2), speckle_rate=2e-4,
                           baseline_m=REALSENSE_BASELINE[model], model=model)  # fmt: skip
    raise InputError("--sensor", f"unknown sensor '{name}', expected kinect, tof, kinect-v2, realsense or realsense-d455")


def kinect_sigma(z_m: np.ndarray) -> np.ndarray:
    """Kinect v1 axial noise, sigma in metres at depth ``z_m`` metres."""
    return KINECT_SIGMA_COEF * np.asarray(z_m, dtype=np.float64) ** 2


def kinect_step(z_m: np.ndarray) -> np.ndarray:
    """Kinect v1 depth quantisation step (metres) at depth ``z_m``: one 1/8 pixel of disparity."""
    z = np.asarray(z_m, dtype=np.float64)
    return z * z / (KINECT_SUBPIXEL * KINECT_FOCAL_NATIVE * KINECT_BASELINE)


def tof_sigma(r_m: np.ndarray, sigma: tuple = TOF_SIGMA) -> np.ndarray:
    """ToF noise along the ray, sigma = a + b r^2 in metres at range ``r_m`` (``sigma`` (a, b))."""
    return sigma[0] + sigma[1] * np.asarray(r_m, dtype=np.float64) ** 2


def _to_mm(z_m: np.ndarray, valid: np.ndarray) -> np.ndarray:
    mm = np.where(valid, np.round(z_m * 1000.0), 0.0)
    return np.clip(mm, 0, 65535).astype(np.uint16)


def _matching_draws(rng: np.random.Generator, h: int, w: int, blur_px: float, speckle_rate: float):
    """The random fields of a matching sensor (Kinect v1, stereo), drawn in this order.

    Returns ``noise`` (H, W) float32 of unit variance, half of it spatially correlated over
    ``blur_px`` (block matching over a window correlates neighbouring disparities);
    ``uniform`` (H, W) float32 in [0, 1); ``speckle`` (H, W) bool, small holes.
    """
    patchy = cv2.GaussianBlur(rng.standard_normal((h, w), dtype=np.float32), (0, 0), blur_px)
    patchy /= max(float(patchy.std()), 1e-6)
    noise = np.sqrt(0.5, dtype=np.float32) * (rng.standard_normal((h, w), dtype=np.float32) + patchy)
    uniform = rng.random((h, w), dtype=np.float32)
    seeds = (rng.random((h, w), dtype=np.float32) < speckle_rate).astype(np.uint8)
    speckle = cv2.dilate(seeds, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))).astype(bool)
    return noise, uniform, speckle


def kinect_measure(
    z_true: np.ndarray, shadow: np.ndarray, sensor: SensorModel, rng: np.random.Generator
) -> np.ndarray:
    """Kinect v1 measurement of a perfect depth image.

    Parameters
    ----------
    z_true : ndarray (H, W) float64, metres (inf where nothing)
    shadow : ndarray (H, W) bool, pixels the projector cannot light
    sensor : SensorModel
    rng : numpy Generator

    Returns
    -------
    depth_mm : ndarray (H, W) uint16, 0 = no measurement
    """
    h, w = z_true.shape
    noise, uniform, speckle = _matching_draws(rng, h, w, max(0.5, 2.0 * w / 640.0), sensor.speckle_rate)
    out = np.empty((h, w), dtype=np.uint16)
    # The correlation window fails mostly on the far side of an edge, where part of it sees
    # the occluder; the near side keeps most of its pixels.
    p = sensor.edge_dropout
    k = sensor.intrinsics
    _kernels.kinect_pixels(
        np.ascontiguousarray(z_true, dtype=np.float64), np.ascontiguousarray(shadow, dtype=np.bool_),
        noise, uniform, speckle, KINECT_RANGE[0], KINECT_RANGE[1], KINECT_SIGMA_COEF,
        KINECT_FOCAL_NATIVE * KINECT_BASELINE, KINECT_SUBPIXEL, p, 0.25 * p, 0.3 * p, 0.05, 0.02,
        k.fx, k.fy, k.cx, k.cy, *KINECT_GRAZING, out,
    )  # fmt: skip
    return out


def measure_shadowed(
    z_true: np.ndarray, shadow: np.ndarray, sensor: SensorModel, rng: np.random.Generator
) -> np.ndarray:
    """The measurement of a sensor with a second viewpoint (:attr:`SensorModel.has_shadow`):
    :func:`kinect_measure` or :func:`realsense_measure`."""
    if sensor.name == "realsense":
        return realsense_measure(z_true, shadow, sensor, rng)
    return kinect_measure(z_true, shadow, sensor, rng)


def realsense_sigma(z_m: np.ndarray, sensor: SensorModel) -> np.ndarray:
    """RealSense depth RMS error in metres at depth ``z_m``: z^2 * subpixel / (f b)."""
    z = np.asarray(z_m, dtype=np.float64)
    return z * z * REALSENSE_SUBPIXEL_RMS / (sensor.intrinsics.fx * sensor.baseline_m)


def realsense_measure(
    z_true: np.ndarray, shadow: np.ndarray, sensor: SensorModel, rng: np.random.Generator
) -> np.ndarray:
    """Active-stereo (RealSense D4xx) measurement of a perfect depth image: the arguments and
    result of :func:`kinect_measure`, ``shadow`` being the pixels the right imager cannot see."""
    h, w = z_true.shape
    k = sensor.intrinsics
    scale = w / 848.0
    # disparity noise, half of it correlated over the matching window (about 7 px at 848x480)
    noise, uniform, speckle = _matching_draws(rng, h, w, max(0.5, 1.5 * scale), sensor.speckle_rate)
    noise_d = np.float32(REALSENSE_SUBPIXEL_RMS) * noise
    # edge fattening: a background pixel next to a nearer surface matches it, more often the
    # nearer to the edge (1 px: 60 %, up to r px: 25 %)
    z = np.where(np.isfinite(z_true), z_true, 1e3).astype(np.float32)
    r = max(1, int(round(3 * scale)))
    near1 = cv2.erode(z, np.ones((3, 3), np.uint8))
    near_r = cv2.erode(z, cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1)))
    fat_draw = rng.random((h, w), dtype=np.float32)
    jump = 0.05 + 0.02 * z
    fat_z = np.where((z - near1 > jump) & (fat_draw < 0.6), near1,
                     np.where((z - near_r > jump) & (fat_draw < 0.25), near_r, 0.0)).astype(np.float64)  # fmt: skip
    out = np.empty((h, w), dtype=np.uint16)
    _kernels.stereo_pixels(
        np.ascontiguousarray(z_true, dtype=np.float64), np.ascontiguousarray(shadow, dtype=np.bool_), fat_z,
        noise_d, uniform, speckle, k.fx * sensor.baseline_m, REALSENSE_SUBPIXEL_STEPS, REALSENSE_DISPARITIES,
        REALSENSE_Z_MAX, 0.5 * sensor.edge_dropout, 0.05, 0.02, k.fx, k.fy, k.cx, k.cy, *REALSENSE_GRAZING, out,
    )  # fmt: skip
    return out


def realsense_filters(depth_mm: np.ndarray, sensor: SensorModel, spatial: bool = True,
                      temporal: bool = True) -> np.ndarray:  # fmt: skip
    """The RealSense SDK's post-processing filters (its defaults) on a measured sequence.

    As in the SDK viewer's chain, depth is turned into disparity (in 1/32 px), filtered, and
    turned back; the filters' ``delta`` is in those units (20: 0.6 px of disparity, well above
    the 0.08 px noise, well below a person's edge against a wall).

    Parameters
    ----------
    depth_mm : ndarray (T, H, W) uint16, 0 = no measurement
    sensor : SensorModel of the sequence (its focal length and baseline)
    spatial : the edge-preserving spatial filter (alpha 0.5, delta 20, 2 iterations, no hole
        filling), per frame
    temporal : the temporal filter (alpha 0.4, delta 20; a hole keeps the last value while the
        pixel was valid in 2 of the last 4 frames)

    Returns
    -------
    depth_mm : ndarray (T, H, W) uint16, filtered (a new array)
    """
    depth = np.asarray(depth_mm)
    if not (spatial or temporal):
        return depth.copy()
    units = sensor.intrinsics.fx * sensor.baseline_m * 1000.0 * REALSENSE_SUBPIXEL_STEPS  # disparity x mm
    with np.errstate(divide="ignore"):
        frames = np.where(depth > 0, units / depth.astype(np.float64), 0.0)
    if spatial:
        alpha, delta, iterations = REALSENSE_SPATIAL
        for f in frames:
            _kernels.spatial_filter(f, alpha, delta, iterations)
    if temporal:
        alpha, delta, (need, window) = REALSENSE_TEMPORAL
        last = np.zeros(frames.shape[1:])
        history = np.zeros((window,) + frames.shape[1:], dtype=np.uint8)
        for t, cur in enumerate(frames):
            valid = cur > 0
            blend = valid & (last > 0) & (np.abs(cur - last) < delta)
            res = np.where(blend, alpha * cur + (1.0 - alpha) * last, cur)
            hold = ~valid & (last > 0) & (history.sum(axis=0) >= need)
            res = np.where(hold, last, np.where(valid, res, 0.0))
            history[t % window] = valid
            frames[t] = last = res
    with np.errstate(divide="ignore"):
        mm = np.where(frames > 0, np.round(units / np.where(frames > 0, frames, 1.0)), 0.0)
    return np.clip(mm, 0, 65535).astype(np.uint16)


def tof_measure(z_true: np.ndarray, sensor: SensorModel, rng: np.random.Generator) -> np.ndarray:
    """Time-of-flight measurement of a perfect depth image (flying pixels at edges, noise).

    Parameters
    ----------
    z_true : ndarray (H, W) float64, metres (inf where nothing)

    Returns
    -------
    depth_mm : ndarray (H, W) uint16, 0 = no measurement
    """
    k = sensor.intrinsics
    h, w = z_true.shape
    v, u = np.mgrid[0:h, 0:w]
    ray_z = 1.0 / np.sqrt(((u - k.cx) / k.fx) ** 2 + ((v - k.cy) / k.fy) ** 2 + 1.0)  # z per unit of range
    finite = np.isfinite(z_true)
    near, far = sensor.depth_range
    z = np.where(finite, z_true, far * 2)
    z_near = cv2.erode(z, np.ones((3, 3), np.uint8))
    z_far = cv2.dilate(z, np.ones((3, 3), np.uint8))
    side = np.empty(z.shape, dtype=np.int8)
    _kernels.edge_sides(np.ascontiguousarray(z), 0.1, 0.0, side)
    edge = side != 0
    if sensor.tof_edge_dropout > 0.0:
        dropped = edge & (rng.random(z.shape, dtype=np.float32) < sensor.tof_edge_dropout)
        edge &= ~dropped
    else:
        dropped = None
    flying = edge & (rng.random(z.shape, dtype=np.float32) < sensor.flying_rate)
    mix = rng.random(z.shape)
    z = np.where(flying, mix * z_near + (1 - mix) * z_far, z)
    r = z / ray_z
    r_noisy = r + rng.normal(size=z.shape) * tof_sigma(r, sensor.tof_sigma)
    z_noisy = r_noisy * ray_z
    valid = finite & (r >= near) & (r <= far) & (z_noisy > 0)
    if dropped is not None:
        valid &= ~dropped
    return _to_mm(z_noisy, valid)


def imperfect_mask(
    mask_true: np.ndarray,
    depth_mm: np.ndarray,
    floor_near_feet: np.ndarray,
    rng: np.random.Generator,
    jitter_px: float = 1.2,
) -> np.ndarray:
    """A realistically imperfect foreground mask, as a background-subtraction step gives.

    The boundary moves in and out by 1-2 px (a smooth random field added to the signed distance
    to the true boundary), some floor pixels at the feet join the mask, and pixels with no
    depth measurement leave it.

    Parameters
    ----------
    mask_true : ndarray (H, W) bool
    depth_mm : ndarray (H, W) uint16, the measured depth (0 = missing)
    floor_near_feet : ndarray (H, W) bool, floor pixels within about 10 cm of a foot
    rng : numpy Generator
    jitter_px : float, standard deviation of the boundary displacement in pixels

    Returns
    -------
    mask : ndarray (H, W) bool
    """
    # Floor pixels touching the feet (within 2 px of the silhouette) join it: a depth threshold
    # cannot part a sole from the floor it stands on.
    touching = cv2.dilate(mask_true.astype(np.uint8), np.ones((5, 5), np.uint8)).astype(bool)
    mask = floor_near_feet & touching & (rng.random(mask_true.shape, dtype=np.float32) < 0.6)
    rows = np.nonzero(mask_true.any(axis=1))[0]
    cols = np.nonzero(mask_true.any(axis=0))[0]
    if rows.size:
        # Only a band of a few pixels around the person can change: work on its bounding box.
        pad = int(np.ceil(6 * jitter_px)) + 8
        v0, v1 = max(0, rows[0] - pad), min(mask.shape[0], rows[-1] + pad + 1)
        u0, u1 = max(0, cols[0] - pad), min(mask.shape[1], cols[-1] + pad + 1)
        crop = mask_true[v0:v1, u0:u1]
        m = crop.astype(np.uint8)
        inside = cv2.distanceTransform(m, cv2.DIST_L2, 3)
        outside = cv2.distanceTransform(1 - m, cv2.DIST_L2, 3)
        signed = np.where(crop, inside, -outside + 1.0)  # > 0.5 inside, < 0.5 outside
        field = cv2.GaussianBlur(rng.standard_normal(m.shape, dtype=np.float32), (0, 0), 2.5)
        field *= jitter_px / max(float(field.std()), 1e-6)
        mask[v0:v1, u0:u1] |= signed + field > 0.5
    return mask & (depth_mm > 0)
