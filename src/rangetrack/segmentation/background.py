"""Per-pixel background depth model: given frames of the empty scene, or learnt on the fly."""

from __future__ import annotations

import warnings

import numpy as np

from . import _kernels


def noise_threshold_m(z_m: np.ndarray, base_m: float, per_m2: float) -> np.ndarray:
    """Foreground threshold growing with depth like structured-light depth noise (~z^2).

    Parameters
    ----------
    z_m : ndarray (H, W) float32, depth in metres
    base_m : float, threshold at zero depth, metres
    per_m2 : float, growth in metres per square metre of depth

    Returns
    -------
    thr_m : ndarray (H, W) float32, metres
    """
    return (base_m + per_m2 * z_m * z_m).astype(np.float32, copy=False)


class BackgroundModel:
    """Background depth per pixel, and whether it is known to be the background.

    Either built from frames of the empty scene (:meth:`from_frames`: median and spread of the
    measurements, every pixel certain) or learnt from the frames being segmented
    (:meth:`learn`): the farthest stable surface seen at each pixel, certain once something
    moved away in front of it or once it stayed unchanged outside the person for
    ``absorb_frames`` frames. Until a pixel is certain, whatever it measures stays a foreground
    candidate and the floor and component steps decide.

    Parameters
    ----------
    shape : (H, W)
    base_m, per_m2 : float
        Foreground threshold ``base_m + per_m2 * z^2`` (metres).
    spread_factor : float
        With given frames, the threshold is at least this many robust standard deviations of
        the pixel's background measurements.
    alpha : float
        Weight of a new measurement when averaging the background in.
    absorb_frames : int
        Frames a pixel must stay unchanged outside the person to count as background.

    Attributes
    ----------
    bg_m : ndarray (H, W) float32, background depth in metres, 0 = unknown
    certain : ndarray (H, W) bool
    extra_thr_m : ndarray (H, W) float32, per-pixel threshold floor from the measured spread
    learning : bool, whether :meth:`learn` updates the model (False with given frames)
    """

    def __init__(
        self,
        shape: tuple[int, int],
        base_m: float = 0.05,
        per_m2: float = 0.01,
        spread_factor: float = 4.0,
        alpha: float = 0.05,
        absorb_frames: int = 30,
    ):
        h, w = shape
        self.base_m = float(base_m)
        self.per_m2 = float(per_m2)
        self.spread_factor = float(spread_factor)
        self.alpha = float(alpha)
        self.absorb_frames = int(absorb_frames)
        self.bg_m = np.zeros((h, w), np.float32)
        self.certain = np.zeros((h, w), bool)
        self.still = np.zeros((h, w), np.int32)
        self.extra_thr_m = np.zeros((h, w), np.float32)
        self.learning = True

    @classmethod
    def from_frames(cls, frames_mm: np.ndarray, **kwargs) -> "BackgroundModel":
        """Model of the empty scene from K depth frames.

        Parameters
        ----------
        frames_mm : ndarray (K, H, W) uint16, millimetres, 0 = no measurement
        **kwargs : thresholds, as for the constructor

        Pixels measured in fewer than half the frames have no background: anything measured
        there later is in front of it (the scene was out of range or absorbing there).
        """
        frames = np.asarray(frames_mm)
        model = cls(frames.shape[1:], **kwargs)
        z = frames.astype(np.float32) * np.float32(1e-3)
        z[z <= 0] = np.nan
        n_valid = np.sum(~np.isnan(z), axis=0)
        known = n_valid * 2 >= len(frames)
        with warnings.catch_warnings():
            # all-NaN columns (never measured) are expected; they are masked by ``known``
            warnings.simplefilter("ignore", RuntimeWarning)
            median = np.nanmedian(z, axis=0)
            mad = np.nanmedian(np.abs(z - median), axis=0)
        model.bg_m = np.where(known, median, 0).astype(np.float32)
        model.extra_thr_m = np.where(known, model.spread_factor * 1.4826 * mad, 0).astype(np.float32)
        model.certain[:] = True
        model.learning = False
        return model

    def threshold_m(self, z_m: np.ndarray) -> np.ndarray:
        """Foreground threshold per pixel, (H, W) float32 metres, at the background's depth."""
        ref = np.where(self.bg_m > 0, self.bg_m, z_m)
        return np.maximum(noise_threshold_m(ref, self.base_m, self.per_m2), self.extra_thr_m)

    def candidates(self, z_m: np.ndarray, thr_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels that may be foreground, and those that are foreground for sure.

        Parameters
        ----------
        z_m : ndarray (H, W) float32, depth in metres, 0 = no measurement
        thr_m : ndarray (H, W) float32, from :meth:`threshold_m`

        Returns
        -------
        candidate : ndarray (H, W) bool
            Measured, and not on a certain background: in front of it, or where the
            background is not known yet.
        evidence : ndarray (H, W) bool
            Measured in front of a certain, known background: something moved there.
        """
        valid = z_m > 0
        known = self.bg_m > 0
        in_front = valid & known & (z_m < self.bg_m - thr_m)
        evidence = in_front & self.certain
        candidate = (valid & (~self.certain | ~known)) | in_front
        return candidate, evidence

    def weak_candidates(self, z_m: np.ndarray, thr_m: np.ndarray, factor: float) -> np.ndarray:
        """Pixels in front of a certain background by ``factor`` times the threshold only.

        Too close to the background to be foreground on their own, but a person's hand on the
        floor or back against the wall is there: they may join a mask they continue.

        Returns
        -------
        ndarray (H, W) bool
        """
        valid = z_m > 0
        return valid & self.certain & (self.bg_m > 0) & (z_m < self.bg_m - factor * thr_m) & (
            z_m >= self.bg_m - thr_m
        )

    def learn(self, z_m: np.ndarray, frozen: np.ndarray, near: np.ndarray, thr_m: np.ndarray) -> None:
        """Update the learnt model with a frame, leaving the pixels in ``frozen`` alone.

        Parameters
        ----------
        z_m : ndarray (H, W) float32, depth in metres, 0 = no measurement
        frozen : ndarray (H, W) bool, the person (dilated): never background evidence
        near : ndarray (H, W) bool, around the person: not absorbed by staying unchanged
        thr_m : ndarray (H, W) float32
        """
        if not self.learning:
            return
        _kernels.update_background(
            self.bg_m, self.certain, self.still, z_m, frozen, near, thr_m, self.alpha, self.absorb_frames
        )
