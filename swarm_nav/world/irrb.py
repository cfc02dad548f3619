"""Named medium presets: noise models of a real range-and-bearing board (`medium.preset`).

`epuck_irrb`: the e-puck range-and-bearing board (Gutiérrez et al., "Open E-puck Range &
Bearing miniaturized board for local communication in swarm robotics", ICRA 2009) as the
e-puck plugin of the ARGoS simulator models it from readings of real boards (its
`epuck_range_and_bearing` sensor with `real_range_noise`; Garattoni, Francesca, Brutschy,
Pinciroli and Birattari, "Software infrastructure for e-puck (and TAM)", IRIDIA technical
report TR/IRIDIA/2015-004):

- The board measures a received intensity, and the range is computed from it. At a
  surface-to-surface distance d (cm) the intensity I is log-normal, ln I ~ N(mu(d),
  sigma(d)^2), mu and sigma linear between the measured points of TABLE (constant beyond
  them); the range reported is exp(A + B I) cm. Here d = 100 x the centre distance - 2 x 3.5
  cm (the model's e-puck radius), and the reported range gets the 7 cm back, so that it is a
  centre distance as the rest of the medium's ranges. The intensity's normal is the link's
  additive range normal of the world's streams (swarm_nav.core.streams.WorldStreams).
- A robot takes at most RECEPTIONS_PER_TICK messages per control step, the nearest ("in
  reality you receive up to 5 packets", the plugin's documentation of `max_packets`).
- Bearing noise and packet loss: neither source gives a figure (the plugin leaves both to the
  user); the preset adds none, and `medium.bearing_noise_std_rad` and `medium.packet_loss`
  apply as configured.

docs/REPRODUCTION_SETUP.md tabulates what the model gives (bias and spread of the range by
distance); tests/unit/test_irrb.py checks the medium against it.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from swarm_nav.core import libm
from swarm_nav.core.params import MediumParams

PRESETS = ("none", "epuck_irrb")

# (d cm, mu, sigma) of ln I at each measured surface-to-surface distance.
TABLE = (
    (0.0, 7.646890, 0.3570609),
    (2.0, 7.596525, 0.3192310),
    (5.0, 7.249550, 0.1926492),
    (10.0, 7.084636, 0.1529397),
    (15.0, 6.984497, 0.1092330),
    (30.0, 6.917447, 0.1216533),
    (45.0, 6.823188, 0.1531546),
    (60.0, 6.828551, 0.1418425),
    (80.0, 6.828551, 0.1418425),
)
A = 9.06422181283387  # range (cm) = exp(A + B I)
B = -0.00565074879677167
BODY_RADIUS_CM = 3.5
RECEPTIONS_PER_TICK = 5

_D = np.array([row[0] for row in TABLE])
_MU = np.array([row[1] for row in TABLE])
_SIGMA = np.array([row[2] for row in TABLE])


def epuck_irrb_range(true_range_m: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The board's measured centre distances (m) for true centre distances, given one standard
    normal per delivery."""
    d_cm = 100.0 * np.asarray(true_range_m, dtype=np.float64) - 2.0 * BODY_RADIUS_CM
    intensity = libm.exp(np.interp(d_cm, _D, _MU) + np.interp(d_cm, _D, _SIGMA) * normal)
    return (libm.exp(A + B * intensity) + 2.0 * BODY_RADIUS_CM) / 100.0


def resolve(params: MediumParams) -> MediumParams:
    """The medium's parameters with the preset applied: epuck_irrb caps the receptions per tick
    at RECEPTIONS_PER_TICK unless a cap is configured. Raises ValueError for an unknown
    preset, or for Gaussian range noise configured alongside a preset's range model."""
    if params.preset not in PRESETS:
        raise ValueError(f"medium.preset: {params.preset!r}; allowed: {', '.join(PRESETS)}")
    if params.preset == "none":
        return params
    for key in ("range_noise_std_m", "range_noise_rel"):
        if getattr(params, key) != 0.0:
            raise ValueError(f"medium.{key}: {getattr(params, key)!r} with medium.preset "
                             f"{params.preset}, whose range model replaces the Gaussian "
                             "range noise; set it to 0")
    cap = params.max_receptions_per_tick or RECEPTIONS_PER_TICK
    return dataclasses.replace(params, max_receptions_per_tick=cap)
