"""Tactile features S1 and S2 (METHOD.md "Tactile features"; paper Eqs. (1) and (2)).

Choices the paper leaves open, made here:

- **Which markers count.** A marker counts when it is valid (the driver's mask), finite, within
  ``max_displacement_mm`` of its reference, and *in contact*: indented along -z by more than
  ``contact_threshold_mm``, or, for a sensor without an indentation channel, in the driver's
  ``frame.contact`` mask. N in Eqs. (1)-(2) is the number of such markers, so markers off the
  patch neither dilute nor corrupt S1 and S2.
- **The reference point for S2** is the centroid of the contact patch, the markers' reference
  positions (position minus displacement) weighted by their indentation (uniformly, when the
  driver gives the contact mask). The controller cannot know the object's centre of mass; the
  patch centroid is what the sensor can see.
- **r~_i** is the unit vector *from marker i to the centroid*, as the paper writes it. With that
  convention a rotation of the object by +φ about the sensor normal n gives S2 = -φ·mean|r_i|.
- **|S1| in thresholds and the loss** is the tangential magnitude |S1 - (S1·n)n|. S1's normal part is
  the mean indentation, which grows with grip force; counting it would make the constraint-based
  action raise the force because the force is high (a positive feedback).
- **The mean indentation** |S1·n| of each finger (S1's normal part), averaged over the fingers,
  is kept beside S1: the ratio |S1_t| / |S1·n| is, for a gel whose shear and normal stiffness per
  marker are alike, the patch's friction utilisation F_t / F_n (``task.slip_threshold_ratio``).
- **Combining two fingers** (:func:`hand_features`): S1 is averaged in the hand frame through each
  sensor's R_HC. S2 is turned into a rotation tendency about the hand's pivot axis a_H and signed so
  that **S2 > 0 means rotation in the commanded direction** (the sign of the phase's target).
"""
from __future__ import annotations

import math

from dataclasses import dataclass

import numpy as np

from tacframe.geometry import norm
from tacframe.interfaces import TactileFrame

_Z = np.array([0.0, 0.0, 1.0])


@dataclass
class SensorFeatures:
    """S1 (mm, sensor frame), S2 (mm), the contact normal and the patch, for one sensor."""

    s1_mm: np.ndarray
    s2_mm: float
    normal: np.ndarray
    centroid_mm: np.ndarray
    contact_count: int


@dataclass
class Features:
    """The two fingers combined in the hand frame H."""

    s1_mm: np.ndarray          # mean S1 in H
    s1_tangential_mm: np.ndarray
    slip_mm: float             # |S1| as the thresholds and the loss use it (tangential)
    s2_mm: float               # signed: > 0 is rotation in the commanded direction
    normal_hand: np.ndarray    # the contact normal line in H, oriented along the pivot axis
    contact_count: int
    per_sensor: list[SensorFeatures]
    indentation_mm: float = 0.0    # |S1 · n| per finger, the mean indentation, averaged

    @property
    def in_contact(self) -> bool:
        return self.contact_count > 0


def contact_mask(frame: TactileFrame, contact_threshold_mm: float,
                 max_displacement_mm: float) -> np.ndarray:
    """Markers that count: valid, finite, in range, and indented beyond the threshold."""
    d, p = frame.displacements_mm, frame.positions_mm
    if frame.contact is not None:
        mask = frame.valid & frame.contact
    else:
        mask = frame.valid & (d[:, 2] < -contact_threshold_mm)
    # The usual frame is all finite and in range: three scalar reductions prove it (a NaN makes
    # max and min NaN and the tests False). Only a frame with bad readings pays per-row checks.
    if not (d.max() <= max_displacement_mm and d.min() >= -max_displacement_mm
            and math.isfinite(float(p.sum()))):
        with np.errstate(invalid="ignore"):
            mask &= (np.abs(d) <= max_displacement_mm).all(axis=1) & np.isfinite(p).all(axis=1)
    return mask


def tangential_slip(d_mm: np.ndarray) -> np.ndarray:
    """S1 = (1/N) Σ_i d_i, the tendency to tangential slip (Eq. (1)). ``d_mm``: (N, 3) in contact."""
    n = d_mm.shape[0]
    return _weights(n) @ d_mm               # a matrix product beats mean(axis=0) on (N, 3)


_WEIGHTS: dict[int, np.ndarray] = {}


def _weights(n: int) -> np.ndarray:
    """1/n repeated n times, cached: marker counts repeat from frame to frame."""
    w = _WEIGHTS.get(n)
    if w is None:
        if len(_WEIGHTS) > 4096:
            _WEIGHTS.clear()
        w = _WEIGHTS[n] = np.full(n, 1.0 / n)
    return w


def contact_normal(frame: TactileFrame, idx: np.ndarray) -> np.ndarray:
    """n: the mean of the in-contact markers' normals when the sensor gives them, else +z."""
    if frame.normals is None:
        return _Z
    n = np.take(frame.normals, idx, axis=0).mean(axis=0)
    size = norm(n)
    if not np.isfinite(size) or size < 1e-9:
        return _Z
    return n / size


def patch_centroid(ref_mm: np.ndarray, indentation_mm: np.ndarray) -> np.ndarray:
    """The contact-patch centroid: reference positions weighted by indentation."""
    w = indentation_mm
    return (w @ ref_mm) / w.sum()


def rotational_slip(ref_mm: np.ndarray, d_mm: np.ndarray, centroid_mm: np.ndarray,
                    normal: np.ndarray) -> float:
    """S2 = (1/N) Σ_i (r~_i × d_i) · n, r~_i the unit vector from marker i to the centroid (Eq. (2)).

    About the sensor's +z (no normals given), (r × d)·z = r_x d_y - r_y d_x; about a given n,
    (r × d)·n = r · (d × n) = r · (d K) with K = [n]_x, which avoids a per-row cross product.
    """
    r = centroid_mm - ref_mm
    if normal is _Z:                        # (r × d) · z = r_x d_y - r_y d_x
        num = r[:, 0] * d_mm[:, 1] - r[:, 1] * d_mm[:, 0]
    else:
        nx, ny, nz = normal
        K = np.array([[0.0, -nz, ny], [nz, 0.0, -nx], [-ny, nx, 0.0]])
        num = np.einsum("ij,ij->i", r, d_mm @ K)
    # A marker at the centroid has no direction; its numerator is 0, so flooring |r| is enough.
    r2 = np.einsum("ij,ij->i", r, r)
    return float(num @ (r2 + 1e-18) ** -0.5) / num.shape[0]


def sensor_features(frame: TactileFrame, contact_threshold_mm: float = 0.02,
                    max_displacement_mm: float = 5.0) -> SensorFeatures:
    """S1, S2, n and the patch of one sensor, from the markers that count."""
    idx = contact_mask(frame, contact_threshold_mm, max_displacement_mm).nonzero()[0]
    if idx.size == 0:
        return SensorFeatures(np.zeros(3), 0.0, _Z, np.zeros(3), 0)
    d = np.take(frame.displacements_mm, idx, axis=0)     # take gathers rows faster than [idx]
    ref = np.take(frame.positions_mm, idx, axis=0) - d
    n = contact_normal(frame, idx)
    c = patch_centroid(ref, -d[:, 2] if frame.contact is None else _weights(idx.size))
    return SensorFeatures(tangential_slip(d), rotational_slip(ref, d, c, n), n, c, int(idx.size))


def tangential_part(v: np.ndarray, n: np.ndarray) -> np.ndarray:
    """v - (v·n) n: the normal component projected out (METHOD.md's fix of the paper's e_tan)."""
    return v - float(v @ n) * n


def shear_ratio(f: SensorFeatures) -> float | None:
    """|S1_t| / |S1·n| of one sensor: the share of its patch's load carried as shear (a gel
    whose shear and normal stiffness per marker are alike; the ratio
    ``task.slip_threshold_ratio`` bounds), or None off contact."""
    indentation = abs(float(f.s1_mm @ f.normal))
    if f.contact_count == 0 or indentation <= 0.0:
        return None
    return norm(tangential_part(f.s1_mm, f.normal)) / indentation


def hand_features(per_sensor: list[SensorFeatures], R_HC: list[np.ndarray],
                  pivot_axis_hand: np.ndarray, direction: float) -> Features:
    """Combine the fingers in the hand frame.

    S1_H = mean_f R_HC,f S1_f. The normal line n_H is the mean of the sensors' normals in H, each
    flipped onto the pivot axis a_H. The rotation tendency about a_H from finger f is
    -S2_f (n_f^H · a_H) (the minus undoes r~ pointing to the centroid); S2 is their mean times the
    commanded direction (+1 or -1).
    """
    count = 0
    s1 = n_sum = None
    twist = indentation = 0.0
    k = 0
    for f, R in zip(per_sensor, R_HC):
        if f.contact_count == 0:
            continue
        count += f.contact_count
        k += 1
        s1_h = R @ f.s1_mm
        n_h = R @ f.normal
        along = float(n_h @ pivot_axis_hand)
        if along < 0:
            n_h = -n_h
        s1 = s1_h if s1 is None else s1 + s1_h
        n_sum = n_h if n_sum is None else n_sum + n_h
        twist -= f.s2_mm * along
        indentation += abs(float(f.s1_mm @ f.normal))
    if k == 0:
        z = np.zeros(3)
        return Features(z, z, 0.0, 0.0, pivot_axis_hand, 0, per_sensor)
    s1 = s1 / k
    n_hand = n_sum / (norm(n_sum) or 1.0)
    s1_t = tangential_part(s1, n_hand)
    return Features(s1, s1_t, norm(s1_t), direction * twist / k, n_hand, count, per_sensor,
                    indentation / k)
