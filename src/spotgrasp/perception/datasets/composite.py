"""Rendered objects on real photographs: the cut-and-paste route from synthetic data to real images.

A detector trained only on the simulator's floors learns the floor: on real photographs the
shipped ones saw bears in carpets and bedspreads. Pasting the rendered objects (their
segmentation masks, so only their visible pixels) onto crops of real photos of rooms, with the
edges blended in several ways (Dwibedi et al. 2017, arXiv 1708.01642: a mix of hard and blurred
edges keeps the network from keying on the seam) and one camera response over the whole
composite (exposure, white balance, gamma), teaches it what a bear is against the world's clutter
instead. Photos come in through perception/datasets/photos.py, which leaves out the reserved ones.
"""

from __future__ import annotations

import cv2
import numpy as np

P_PHOTO = 0.7  # share of views pasted onto a photo when a dataset has backgrounds
CROP_SHARE = (0.35, 1.0)  # side of a photo's crop as a share of the largest that fits
P_HARD_EDGE = 0.3  # else the paste's alpha is blurred by EDGE_SIGMA
EDGE_SIGMA = (0.5, 1.5)  # px at the stored resolution
# the camera response over a composite, so object and background share one exposure
EXPOSURE = (0.6, 1.5)  # gain
WHITE_BALANCE = 0.15  # per-channel gain 1 +- this
GAMMA = (0.8, 1.25)
BACKDROP_SIDE = 800  # px: photos are kept at most this size for pasting (stored images <= 640)


def encode_backdrops(photos: list[np.ndarray]) -> tuple[bytes, ...]:
    """BGR photos as JPEG bytes, small enough to send to every rendering job."""
    encoded = []
    for photo in photos:
        scale = min(1.0, BACKDROP_SIDE / max(photo.shape[:2]))
        if scale < 1.0:
            size = (round(photo.shape[1] * scale), round(photo.shape[0] * scale))
            photo = cv2.resize(photo, size, interpolation=cv2.INTER_AREA)
        encoded.append(cv2.imencode(".jpg", photo, [cv2.IMWRITE_JPEG_QUALITY, 92])[1].tobytes())
    return tuple(encoded)


def pick_backdrop(backdrops: tuple[bytes, ...], rng: np.random.Generator) -> np.ndarray | None:
    """A photo (RGB) for one view in P_PHOTO of views, else None; no draw without backdrops, so a
    dataset made without them is the same as before they existed."""
    if not backdrops or rng.random() >= P_PHOTO:
        return None
    data = backdrops[int(rng.integers(len(backdrops)))]
    photo = cv2.imdecode(np.frombuffer(data, np.uint8), cv2.IMREAD_COLOR)
    return cv2.cvtColor(photo, cv2.COLOR_BGR2RGB)


def paste_on_photo(
    image: np.ndarray, keep: np.ndarray, photo: np.ndarray, rng: np.random.Generator
) -> np.ndarray:
    """The `keep` pixels of a rendered image (its objects and robot) over a random crop of
    `photo` (RGB) at the image's size, then one camera response over the whole."""
    height, width = image.shape[:2]
    backdrop = crop_to(photo, (width, height), rng)
    if image.ndim == 2:
        backdrop = cv2.cvtColor(backdrop, cv2.COLOR_RGB2GRAY)
    alpha = keep.astype(np.float32)
    if rng.random() >= P_HARD_EDGE:
        alpha = cv2.GaussianBlur(alpha, (0, 0), float(rng.uniform(*EDGE_SIGMA)))
    if image.ndim == 3:
        alpha = alpha[..., None]
    mixed = alpha * image.astype(np.float32) + (1.0 - alpha) * backdrop.astype(np.float32)
    return camera_response(mixed, rng)


def crop_to(photo: np.ndarray, size: tuple[int, int], rng: np.random.Generator) -> np.ndarray:
    """A random crop of the photo with the aspect of `size` (width, height), maybe mirrored,
    resized to it."""
    width, height = size
    rows, cols = photo.shape[:2]
    fit = min(rows / height, cols / width)
    share = rng.uniform(*CROP_SHARE)
    crop_w, crop_h = max(1, int(width * fit * share)), max(1, int(height * fit * share))
    top = int(rng.integers(rows - crop_h + 1))
    left = int(rng.integers(cols - crop_w + 1))
    crop = photo[top : top + crop_h, left : left + crop_w]
    if rng.random() < 0.5:
        crop = crop[:, ::-1]
    shrink = crop_w > width
    return cv2.resize(crop, size, interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def camera_response(image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Exposure, white balance and gamma drawn for one shot, on a float image in 0-255."""
    gain = rng.uniform(*EXPOSURE)
    if image.ndim == 3:
        gain = gain * rng.uniform(1.0 - WHITE_BALANCE, 1.0 + WHITE_BALANCE, 3)
    out = np.clip(image * gain / 255.0, 0.0, 1.0) ** rng.uniform(*GAMMA)
    return (255.0 * out).astype(np.uint8)
