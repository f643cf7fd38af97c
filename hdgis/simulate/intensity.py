"""What a scanner records as intensity: reflectivity seen through range, incidence and channel.

The recorded level of an echo is

    reflectivity x ((1 - w) + w cos(incidence)) x exp(-range / L) x speckle x channel gain x scale

clipped at the receiver's saturation level and rounded to the sensor's bits. The
``basic`` model is what the simulator always did (a mild 250 m fall-off, a bright road
far away); ``realistic`` is closer to a mobile-mapping survey: intensity falls by e
every 40 m and with Lambertian-like incidence, varies about 20 % from echo to echo,
each laser channel has its own gain (ring patterns), a fifth of the paint is worn, a
kerb the map draws as a road mark is concrete, not paint, and bright targets saturate.

>>> INTENSITY_MODELS["realistic"].range_decay
40.0
>>> intensity_model("basic", speckle=0.3).speckle
0.3
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

import numpy as np

#: Range of each numeric setting: (lowest, lowest excluded, highest or None).
LIMITS: dict[str, tuple[float, bool, float | None]] = {
    "range_decay": (0, True, None), "scale": (0, True, None),
    "incidence": (0, False, 1), "channel_gain": (0, False, 0.9), "speckle": (0, False, 2),
    "worn_fraction": (0, False, 1), "worn_contrast": (0, False, 1), "saturation": (0, True, 1),
}


@dataclass(frozen=True)
class IntensityModel:
    """How the simulated scanner turns a surface's reflectivity into recorded intensity.

    Attributes
    ----------
    range_decay : float
        Range (m) over which intensity falls by a factor e (atmosphere, optics, the
        receiver's range compensation left undone).
    incidence : float
        Weight ``w`` of the incidence fall-off, factor ``(1 - w) + w cos(angle)``:
        0 none, 1 Lambertian.
    channel_gain : float
        Half-width of the spread of the laser channels' gains: each channel's gain is
        drawn uniformly in ``1 +- channel_gain`` (0.3: +-30 %).
    speckle : float
        Standard deviation of the echo-to-echo variation of log intensity.
    worn_fraction, worn_contrast : float
        Share of the painted area that is worn, and how much of paint's extra
        reflectivity over asphalt a worn patch keeps (0: none, 1: fresh).
    unpainted_marks : bool
        Road marks the catalog says are no paint (``painted = false``: kerbs, grass
        strips) reflect as concrete; False: as paint, as every mark did before.
    scale : float
        Recorded level (of LAS's 16-bit range) of a unit-reflectivity target seen
        square-on at zero range.
    saturation : float
        The receiver clips at this fraction of the 16-bit range.
    """

    range_decay: float = 250.0
    incidence: float = 0.75
    channel_gain: float = 0.0
    speckle: float = 0.15
    worn_fraction: float = 0.0
    worn_contrast: float = 0.2
    unpainted_marks: bool = False
    scale: float = 40000.0
    saturation: float = 1.0

    def __post_init__(self) -> None:
        from hdgis.errors import InputError

        for name, (low, strict, high) in LIMITS.items():
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or not (value > low if strict else value >= low) or (high is not None and value > high):
                span = f"in {low}..{high}" if high is not None else f"{'>' if strict else '>='} {low}"
                raise InputError(f"intensity setting {name} must be {span}, got {value!r}")

    def replace(self, **changes) -> IntensityModel:
        return replace(self, **changes)

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}


#: Side (m) of the squares in which paint is worn or not.
WORN_PATCH = 1.0

#: Named models: ``basic`` (the default, unchanged scans) and ``realistic``.
INTENSITY_MODELS: dict[str, IntensityModel] = {
    "basic": IntensityModel(),
    "realistic": IntensityModel(range_decay=40.0, incidence=0.9, channel_gain=0.3, speckle=0.2,
                                worn_fraction=0.2, worn_contrast=0.2, unpainted_marks=True,
                                scale=50000.0, saturation=0.6),
}


def intensity_model(name: str = "basic", **changes) -> IntensityModel:
    """The named model (:data:`INTENSITY_MODELS`) with some settings changed."""
    from hdgis.errors import InputError

    if name not in INTENSITY_MODELS:
        raise InputError(f"intensity model {name!r}: expected one of {', '.join(INTENSITY_MODELS)}")
    return INTENSITY_MODELS[name].replace(**changes)


def channel_gains(model: IntensityModel, beams: int, seed: int) -> np.ndarray:
    """Each laser channel's gain (ones when the model has no spread).

    >>> g = channel_gains(IntensityModel(channel_gain=0.3), 16, seed=0)
    >>> bool(g.min() >= 0.7 and g.max() <= 1.3), channel_gains(IntensityModel(), 2, 0).tolist()
    (True, [1.0, 1.0])
    """
    if model.channel_gain == 0:
        return np.ones(beams)
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x6A1]))
    return 1.0 + rng.uniform(-model.channel_gain, model.channel_gain, beams)


def surface_reflectivity(reflectivity: np.ndarray, paint: np.ndarray, unpainted: np.ndarray,
                         asphalt: float, concrete: float, model: IntensityModel, seed: int,
                         centre: np.ndarray | None = None) -> np.ndarray:
    """Per-triangle reflectivity with the model's worn paint and unpainted marks.

    ``paint``: triangles of paint material; ``unpainted``: mark triangles the catalog
    says are no paint. Paint wears in patches: each ``WORN_PATCH`` m square (by the
    triangles' ``centre``, (M, 2); None: each triangle its own patch) is worn or not,
    drawn with ``seed``.

    >>> rho = surface_reflectivity(np.full(4, 0.65), np.ones(4, bool), np.r_[True, False, False, False],
    ...                            0.12, 0.28, IntensityModel(unpainted_marks=True), 0)
    >>> [round(float(v), 2) for v in rho]
    [0.28, 0.65, 0.65, 0.65]
    """
    out = np.array(reflectivity, np.float32, copy=True)
    if model.worn_fraction > 0:
        if centre is None:
            patch = np.arange(len(out))
        else:
            _, patch = np.unique(np.floor(np.asarray(centre) / WORN_PATCH).astype(np.int64), axis=0,
                                 return_inverse=True)
            patch = patch.reshape(-1)
        draw = np.random.default_rng(np.random.SeedSequence([seed, 0x3A7])).random(int(patch.max(initial=-1)) + 1)
        worn = paint & (draw[patch] < model.worn_fraction)
        out[worn] = asphalt + model.worn_contrast * (out[worn] - asphalt)
    if model.unpainted_marks:
        out[unpainted] = concrete
    return out


def recorded_intensity(rho: np.ndarray, cos_incidence: np.ndarray, distance: np.ndarray,
                       uniform: np.ndarray, gain: np.ndarray | float, model: IntensityModel,
                       bits: int) -> np.ndarray:
    """The uint16 intensity of echoes: ``uniform`` are draws in [0, 1) for the speckle,
    ``gain`` the echo's share of the beam's power times its channel's gain.

    >>> recorded_intensity(np.r_[0.5], np.r_[1.0], np.r_[0.0], np.r_[0.5], 1.0, IntensityModel(), 16).tolist()
    [20000]
    """
    w = model.incidence
    # uniform draws of unit variance: a cheap log-normal-like speckle
    speckle = np.exp(model.speckle * (uniform - 0.5) * 3.464)
    inten = rho * ((1 - w) + w * cos_incidence) * np.exp(distance * (-1 / model.range_decay)) * speckle \
        * (model.scale * gain)
    top = 65535 * model.saturation
    step = 65535 / (2 ** bits - 1)
    if step > 1:  # an n-bit sensor's levels, spread over LAS's 16-bit range
        inten = np.round(np.minimum(inten, top) / step) * step
    return np.minimum(inten, top).astype(np.uint16)
