"""The random road under several wheel tracks at once (an event of several vehicles), each pair
coherent as the road's coherence model gives for their distance apart.

Wheel tracks
------------
Each distinct lateral line the wheels run on (a member's left or right wheels) is a track with
its own road profile; members at the same offset share their tracks. The profiles are coherent
as the road's ``track_coherence`` model gives for each pair's distance apart: with K tracks at
y_1..y_K, line n of the harmonic sum has the coherence matrix G_jk(n) = gamma(n, |y_j - y_k|)
(``campaign.physics.road.coherence``), and the track coefficients are c = H(n) a, with a the
coefficients of K independent random-phase ISO 8608 sums and H the symmetric square root of G
(H H^T = G, negative round-off eigenvalues set to 0). Every track then has the ISO spectrum in
expectation and each pair the model's cross-spectrum (the multivariate spectral representation
of Shinozuka and Deodatis, Appl. Mech. Rev. 44(4), 1991, 191-204). Everything comes from the
job's generator.
"""

from __future__ import annotations

import numpy as np

from campaign.physics.params import RoadParams
from campaign.physics.road.coherence import coherence
from campaign.physics.road.profiles import (
    RoadProfile,
    _check_band,
    _n_samples,
    band_line_power,
    gd_n0,
    moving_average,
    patch_kernel,
)


def track_mixing(model: str, freq: np.ndarray, track_y: np.ndarray) -> np.ndarray:
    """H (n_lines, K, K) with H H^T = G(n), G_jk = gamma(n, |y_j - y_k|) (module docstring).

    Identical tracks (G all ones, rank one) take the exact root ones / sqrt(K): an
    eigendecomposition would leave round-off eigenvalues whose roots (about 1e-8) add noise of
    the other tracks' phases to each track."""
    if model == "identical":
        n = track_y.size
        return np.full((freq.size, n, n), 1.0 / np.sqrt(n))
    gap = np.abs(track_y[:, None] - track_y[None, :])
    g = np.ones((freq.size, *gap.shape))
    for j, k in zip(*np.nonzero(gap > 0.0), strict=True):  # the pairs of tracks
        g[:, j, k] = coherence(model, freq, float(gap[j, k]))
    values, vectors = np.linalg.eigh(g)
    root = np.sqrt(np.clip(values, 0.0, None))
    return np.einsum("lij,lj,lkj->lik", vectors, root, vectors)


def traffic_profile(rng: np.random.Generator, params: RoadParams, x_start: float, x_end: float,
                    track_y: np.ndarray) -> RoadProfile:
    """Random ISO 8608 road over [x_start, x_end] under tracks at ``track_y`` (m), coherent as
    the module docstring says; sampled, windowed and averaged as
    :func:`~campaign.physics.road.iso8608_profile` does. A smooth road draws nothing."""
    track_y = np.asarray(track_y, dtype=float)
    n_tracks, n_out = track_y.size, _n_samples(x_start, x_end, params.dx)
    if params.road_class == "smooth":
        return RoadProfile(x_start, params.dx, np.zeros((n_tracks, n_out)))
    gd_n0(params.road_class, params.gd0_class_a)
    _check_band(params)
    q = (patch_kernel(params.dx, params.patch_length).size - 1) // 2
    n_fft = 1 << (n_out + 2 * q - 1).bit_length()
    length = n_fft * params.dx
    freq = np.arange(n_fft // 2 + 1) / length
    power = band_line_power(freq, 1.0 / length, params)
    power[0] = 0.0
    band = np.flatnonzero(power > 0.0)
    phase = rng.uniform(0.0, 2.0 * np.pi, size=(n_tracks, band.size))
    own = 0.5 * n_fft * np.sqrt(2.0 * power[band]) * np.exp(1j * phase)
    mixed = np.einsum("ljk,kl->jl", track_mixing(params.track_coherence, freq[band], track_y),
                      own)
    coeff = np.zeros((n_tracks, freq.size), dtype=complex)
    coeff[:, band] = mixed
    raw = np.fft.irfft(coeff, n=n_fft, axis=-1)[:, : n_out + 2 * q]
    return RoadProfile(x_start, params.dx, moving_average(raw, params.dx, params.patch_length))
