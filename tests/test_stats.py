"""Tests of campaign.analysis: DAF / FDAF, critical orientations, seed statistics, design moments.

References: the DAF and FDAF definitions of the study's Section 1 (after Cantero et al.; FDAF >=
DAF at the reference section), worked by hand on small tables; the study's equations (10)-(11) for
the planes of known moment states; numpy for the statistics; the bootstrap variance of a sample
mean, sigma_hat^2 / n with the population-form sigma_hat (Efron & Tibshirani 1993, An
Introduction to the Bootstrap, sec. 5.2); the Wood-Armer rules of campaign.physics.moments.planes
for
the design moments.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from campaign import api
from campaign.analysis.amplification import amplification
from campaign.analysis.critical import critical_orientations
from campaign.analysis.design import design_moments, wood_armer_bound
from campaign.analysis.factors import job_factors, node_daf
from campaign.analysis.statistics import (
    bootstrap_mean_ci,
    grouped_statistics,
    row_quantiles,
    seed_statistics,
)
from campaign.engine import build_model, crossing_response, envelopes_from_outputs
from campaign.physics.moments.planes import plane_moments, wood_armer_envelopes
from campaign.physics.params import PlateParams, RoadParams, SolverParams, TruckParams
from campaign.processes import blas_controller
from campaign.stats.stats_tables import compute_stats, load_stats, stats_current

SMOKE = Path(__file__).resolve().parents[1] / "configs" / "smoke.yaml"
EXACT = 1e-12  # hand-worked ratios of exactly representable inputs: round-off only


def _rows(kind, path, speed, seed, job, x, **cols):
    """A hand-made envelope table of one job."""
    n = len(x)
    return pd.DataFrame({"kind": kind, "path": path, "speed": speed, "seed": seed,
                         "job_id": job, "x": np.asarray(x, float), "y": np.zeros(n), **cols})


def _hand_table() -> tuple[pd.DataFrame, pd.DataFrame]:
    """Three nodes on a line; a static job and two crossings of path '1' at 20 m/s."""
    x = [0.0, 1.0, 2.0]
    static = _rows("static", "1", 0.0, -1, "s", x, mx_max=[10.0, 40.0, 0.1],
                   mx_min=[-2.0, -1.0, -0.001], mxy_max=[1.0, 4.0, 2.0],
                   mxy_min=[-3.0, -0.5, -0.01])
    total = pd.concat([
        _rows("total", "1", 20.0, 0, "a", x, mx_max=[12.0, 42.0, 5.0], mx_min=[-3.0, -1.5, -4.0],
              mxy_max=[1.5, 4.0, 2.0], mxy_min=[-3.3, -0.5, -0.1]),
        _rows("total", "1", 20.0, 1, "b", x, mx_max=[11.0, 46.0, 0.2], mx_min=[-2.5, -1.0, -0.1],
              mxy_max=[1.0, 5.0, 2.0], mxy_min=[-3.0, -0.6, -0.2]),
    ], ignore_index=True)
    return static, total


def _factor(f: pd.DataFrame, moment: str, job: str) -> pd.Series:
    return f[(f["moment"] == moment) & (f["job_id"] == job)].iloc[0]


# --- DAF and FDAF on hand-made tables ---------------------------------------------------------


def test_daf_fdaf_of_a_hand_made_table():
    static, total = _hand_table()
    f = job_factors(static, total)
    # Sagging m_x, job a: reference node 1 (static 40), max total 42 -> FDAF 42/40; DAF at the
    # nodes 12/10, 42/40, and node 2 undefined (0.1 < 1 % of 40), so the largest DAF is 1.2.
    a = _factor(f, "mx_sag", "a")
    assert (a.static_max, a.static_x, a.total_max, a.total_x) == (40.0, 1.0, 42.0, 1.0)
    assert a.fdaf == pytest.approx(42 / 40, abs=EXACT)
    assert a.daf_ref == pytest.approx(42 / 40, abs=EXACT)
    assert (a.daf_max, a.daf_max_x) == (pytest.approx(1.2, abs=EXACT), 0.0)
    b = _factor(f, "mx_sag", "b")
    assert b.fdaf == pytest.approx(46 / 40, abs=EXACT) and b.daf_max_x == 1.0
    # Hogging m_x, job a: ratio of negative values. Reference node 0 (static -2); the worst total
    # (-4) is at node 2, whose static -0.001 is below 1 % of 2: FDAF 4/2, DAF(ref) 3/2.
    h = _factor(f, "mx_hog", "a")
    assert (h.static_max, h.static_x, h.total_max, h.total_x) == (-2.0, 0.0, -4.0, 2.0)
    assert h.fdaf == pytest.approx(2.0, abs=EXACT) and h.daf_ref == pytest.approx(1.5, abs=EXACT)
    assert h.daf_max == pytest.approx(1.5, abs=EXACT) and h.daf_max_x == 0.0
    # Negative m_xy, job b: static -3 at node 0 is the reference, total -3 there -> FDAF 1.0;
    # node 2 (|-0.01| < 1 % of 3) is undefined, node 1 has the largest DAF, 0.6/0.5.
    n = _factor(f, "mxy_neg", "b")
    assert n.fdaf == pytest.approx(1.0, abs=EXACT)
    assert n.daf_max == pytest.approx(0.6 / 0.5, abs=EXACT) and n.daf_max_x == 1.0
    # Columns absent from the table give no rows; no plane types without plane tables.
    assert set(f["moment"]) == {"mx_sag", "mx_hog", "mxy_pos", "mxy_neg"}


def test_row_order_does_not_matter_and_mismatched_nodes_are_refused():
    static, total = _hand_table()
    ref = job_factors(static, total)
    shuffled = job_factors(static.sample(frac=1.0, random_state=1),
                           total.sample(frac=1.0, random_state=2))
    pd.testing.assert_frame_equal(ref, shuffled)
    with pytest.raises(ValueError, match="same nodes"):
        job_factors(static, total.assign(x=np.where(total["job_id"] == "b", total["x"] + 0.5,
                                                    total["x"])))


def test_node_daf_is_nan_not_inf_where_the_static_moment_vanishes():
    static, total = _hand_table()
    static.loc[2, "mx_max"] = 0.0  # a support node: DAF undefined
    d = node_daf(static, total)
    sag = d[(d["moment"] == "mx_sag") & (d["job_id"] == "a")].sort_values("x")
    np.testing.assert_allclose(sag["daf"].to_numpy()[:2], [1.2, 1.05], rtol=0, atol=EXACT)
    assert np.isnan(sag["daf"].to_numpy()[2])
    assert not np.isinf(d["daf"]).any()


def test_each_crossing_is_compared_with_the_static_job_of_its_own_path():
    static, total = _hand_table()
    static2 = static.assign(path="2", job_id="s2", mx_max=2.0 * static["mx_max"])
    total2 = total.assign(path="2", job_id=total["job_id"] + "2")
    f = job_factors(pd.concat([static, static2]), pd.concat([total, total2]))
    one, two = _factor(f, "mx_sag", "a"), _factor(f, "mx_sag", "a2")
    assert two.fdaf == pytest.approx(one.fdaf / 2.0, abs=EXACT)
    assert (one.static_max, two.static_max) == (40.0, 80.0)


def test_amplification_arrays_match_the_definitions():
    rng = np.random.default_rng(3)
    static = rng.uniform(0.5, 10.0, (4, 30))
    total = static * rng.uniform(0.9, 1.3, (5, 4, 30))
    amp = amplification(static, total)
    np.testing.assert_allclose(amp.daf, total / static, rtol=1e-15)
    np.testing.assert_allclose(amp.fdaf, total.max(-1) / static.max(-1), rtol=1e-15)
    ref = static.argmax(-1)
    np.testing.assert_allclose(amp.daf_ref, total[:, np.arange(4), ref] / static.max(-1),
                               rtol=1e-15)
    assert np.all(amp.fdaf >= amp.daf_ref)  # the study: FDAF >= DAF at the reference section


# --- critical orientations ---------------------------------------------------------------------


def test_critical_orientations_of_known_moment_states():
    # One moment state per node (envelope = value), planes from equations (10)-(11), theta every
    # 15 degrees. Node A (60, 10, 0): m_n = 60 at 0 (S1), m_nt = 25 sin 2t, 25 at 45 (T1).
    # Node B (5, 30, 0): m_n = 30 at 90 (S2). Nodes C (0, 0, 8) and D (0, 0, -8):
    # m_n = -/+ 8 sin 2t, -8 at 45 (H1, C: the first on a tie) and at 135 (H2, D); on T1 + 45 =
    # 90, m_nt = -m_xy: +8 at D (T2, the positive sense first on a tie).
    states = np.array([[60.0, 10.0, 0.0], [5.0, 30.0, 0.0], [0.0, 0.0, 8.0], [0.0, 0.0, -8.0]])
    theta = np.arange(0.0, 180.0, 15.0)
    mn, mnt = plane_moments(states[:, 0], states[:, 1], states[:, 2], theta)
    planes = pd.DataFrame({
        "path": "2", "job_id": "s",
        "x": np.tile([1.0, 2.0, 3.0, 4.0], theta.size), "y": 0.0,
        "theta": np.repeat(theta, 4), "mn_max": mn.ravel(), "mn_min": mn.ravel(),
        "mnt_max": mnt.ravel(), "mnt_min": mnt.ravel(),
    })
    crit = critical_orientations(planes).set_index("label")
    expected = {"S1": (0, 1, 60), "S2": (90, 2, 30), "H1": (45, 3, -8), "H2": (135, 4, -8),
                "T1": (45, 1, 25), "T2": (90, 4, 8)}
    for label, (t, x, value) in expected.items():
        row = crit.loc[label]
        assert (row.theta, row.x) == (t, x), label
        assert row.value == pytest.approx(value, abs=1e-12), label


# --- statistics over seeds ---------------------------------------------------------------------


def _grouped_sample(seed: int = 5) -> pd.DataFrame:
    """Groups of 1 to 40 values, some NaN, under two keys (one of them NaN for a group)."""
    rng = np.random.default_rng(seed)
    sizes = [1, 2, 7, 7, 40, 13]
    frame = pd.concat([pd.DataFrame({"path": str(k % 3), "cls": None if k == 5 else f"c{k}",
                                     "v": rng.gamma(3.0, 1.0, n)}) for k, n in enumerate(sizes)],
                      ignore_index=True)
    frame.loc[[3, 20], "v"] = np.nan
    return frame


def test_seed_statistics_against_numpy():
    frame = _grouped_sample()
    st = seed_statistics(frame, ["v"], ["path", "cls"])
    assert len(st) == 6
    for _, row in st.iterrows():
        sel = (frame["path"] == row["path"]) & (
            frame["cls"].isna() if pd.isna(row["cls"]) else frame["cls"] == row["cls"])
        v = frame.loc[sel, "v"].dropna().to_numpy()
        assert row["n"] == v.size
        assert row["mean"] == pytest.approx(v.mean(), rel=1e-12)
        for q in (5, 50, 95):
            assert row[f"p{q}"] == pytest.approx(np.percentile(v, q), rel=1e-12)
        if v.size > 1:
            assert row["std"] == pytest.approx(v.std(ddof=1), rel=1e-12)
            assert row["char_normal"] == pytest.approx(v.mean() + 1.645 * v.std(ddof=1),
                                                       rel=1e-12)
            assert row["ci_low"] <= row["mean"] <= row["ci_high"]
            # The vectorised path gives each group the interval of its own sample.
            assert (row["ci_low"], row["ci_high"]) == bootstrap_mean_ci(v)
        else:
            assert np.isnan(row["std"]) and np.isnan(row["ci_low"])


def test_bootstrap_ci_is_reproducible_and_has_the_bootstrap_width():
    rng = np.random.default_rng(11)
    sample = rng.normal(1.05, 0.02, 40)
    ci = bootstrap_mean_ci(sample, seed=7)
    assert ci == bootstrap_mean_ci(sample.copy(), seed=7)
    assert ci != bootstrap_mean_ci(sample, seed=8)
    assert ci[0] < sample.mean() < ci[1]
    # Bootstrap SE of the mean = population-form sd / sqrt(n) (Efron & Tibshirani sec. 5.2); for
    # a normal sample of 40 the percentile interval is close to +/- 1.96 SE. With 20000 resamples
    # the 2.5 % / 97.5 % quantiles carry ~1 % Monte Carlo error, and the bootstrap distribution's
    # deviation from normality for n = 40 a few %, hence 5 %.
    wide = bootstrap_mean_ci(sample, n_boot=20000, seed=7)
    se = sample.std(ddof=0) / np.sqrt(sample.size)
    assert (wide[1] - wide[0]) / 2 == pytest.approx(1.96 * se, rel=0.05)
    assert (wide[1] + wide[0]) / 2 == pytest.approx(sample.mean(), abs=0.1 * se)


def test_bootstrap_cis_do_not_depend_on_the_blas_threads_of_the_process():
    # A report's process (BLAS on every core) finishes a split scenario that its one-thread
    # workers reduced, and a Dask worker may run several threads: the CIs must be the same.
    # The sizes are those of a scenario's node DAF (361 nodes x 100 seeds), where a
    # multi-threaded product rounded some bootstrap means differently.
    rng = np.random.default_rng(5)
    values = rng.normal(1.1, 0.05, (361, 100))
    codes = np.repeat(np.arange(361), 100)
    runs = []
    for threads in (1, 2):
        with blas_controller().limit(limits=threads, user_api="blas"):
            runs.append(grouped_statistics(values.ravel(), codes, 361))
    for k in runs[0]:
        np.testing.assert_array_equal(runs[0][k], runs[1][k])


def test_row_statistics_are_the_grouped_statistics_of_each_row():
    # The node summary takes each node's seeds as one row (every value finite): the same bits
    # as the grouped statistics of the node codes.
    from campaign.analysis.statistics import row_statistics

    values = np.random.default_rng(4).normal(1.1, 0.05, (361, 250))
    rows = row_statistics(values)
    grouped = grouped_statistics(values.ravel(), np.repeat(np.arange(361), 250), 361)
    assert list(rows) == list(grouped)
    for k, v in grouped.items():
        np.testing.assert_array_equal(rows[k], v)
        assert rows[k].dtype == v.dtype
    with pytest.raises(ValueError, match="finite"):
        row_statistics(np.array([[1.0, np.nan]]))


@pytest.mark.parametrize(("n", "n_boot"), [(7, 2000), (100, 1999), (1000, 517), (4000, 1025)])
def test_the_resample_slices_give_the_bits_of_one_product(n, n_boot):
    # The bootstrap weights are formed a slice of resamples at a time (bounded memory at
    # 11,000 seeds): each slice's product must be the bits of the full product's columns.
    from campaign.analysis.statistics import boot_counts, resample_slices

    values = np.random.default_rng(3).normal(1.0, 0.1, (256, n))
    counts = boot_counts(n, n_boot, 0)
    with blas_controller().limit(limits=1, user_api="blas"):
        whole = values @ (counts.T / n)
        sliced = np.hstack([values @ (counts[a:b].T / n) for a, b in resample_slices(n_boot)])
    np.testing.assert_array_equal(sliced, whole)


@pytest.mark.parametrize("n", [30, 100, 1000])
def test_a_groups_statistics_do_not_depend_on_the_groups_beside_it(n):
    # The statistics summarise a scenario's factor rows one piece at a time (an envelope type,
    # a plane type's 180 orientations, ...): every group's bootstrap interval must be the bits
    # of one call over all groups. Unpadded, a product's edge rows (here the last 188 of 700
    # groups, or a lone group) took other BLAS kernels and differed in their last bits.
    rng = np.random.default_rng(1)
    values = rng.normal(1.0, 0.1, (700, n))
    whole = grouped_statistics(values.ravel(), np.repeat(np.arange(700), n), 700)
    for lo, hi in ((0, 181), (181, 362), (362, 700), (5, 6)):
        part = grouped_statistics(values[lo:hi].ravel(), np.repeat(np.arange(hi - lo), n),
                                  hi - lo)
        for k, v in part.items():
            np.testing.assert_array_equal(v, whole[k][lo:hi])


@pytest.mark.parametrize("q", [[0.025, 0.975], [(1 - 0.95) / 2, (1 + 0.95) / 2], [0.0, 0.5, 1.0],
                               [0.3, 0.999]])
def test_row_quantiles_are_numpys_linear_quantiles_bit_for_bit(q):
    # The bootstrap's confidence limits come from one sort of each row of means; they must be
    # numpy's own (the statistics tables are the same whichever computes them): samples of a
    # bootstrap's size and small ones, with ties, and a row with a NaN (left to numpy).
    rng = np.random.default_rng(3)
    for n in (2, 3, 7, 20, 101, 2000):
        values = rng.normal(1.1, 0.05, (40, n))
        values[::3] = np.round(values[::3], 2)
        got, want = row_quantiles(values, q), np.quantile(values, q, axis=1)
        assert got.shape == want.shape and got.tobytes() == want.tobytes()
    values[0, 1] = np.nan
    np.testing.assert_array_equal(row_quantiles(values, q), np.quantile(values, q, axis=1))


# --- design moments ---------------------------------------------------------------------------


def test_wood_armer_bound_hand_cases():
    # Bottom m_x* = max(0, mx_max + max|m_xy|), top m_x* = min(0, mx_min - max|m_xy|), as the
    # study's 'm_x* = m_x + |m_xy|' applied to the envelopes; max|m_xy| = max(3, 5) = 5 here.
    env = pd.DataFrame({"mx_max": [10.0, -10.0], "mx_min": [-2.0, -12.0],
                        "my_max": [1.0, 4.0], "my_min": [-0.5, 1.0],
                        "mxy_max": [3.0, 2.0], "mxy_min": [-5.0, -1.0]})
    wa = wood_armer_bound(env)
    np.testing.assert_array_equal(wa["wa_mx_bottom"], [15.0, 0.0])
    np.testing.assert_array_equal(wa["wa_my_bottom"], [6.0, 6.0])
    np.testing.assert_array_equal(wa["wa_mx_top"], [-7.0, -14.0])
    np.testing.assert_array_equal(wa["wa_my_top"], [-5.5, -1.0])


def _envelopes(mx, my, mxy) -> pd.DataFrame:
    """Per-node envelopes of histories (n_t, n_nodes)."""
    return pd.DataFrame({f"{n}_{k}": getattr(m, k)(axis=0) for n, m in
                         (("mx", mx), ("my", my), ("mxy", mxy)) for k in ("max", "min")})


def test_wood_armer_bound_is_conservative_and_exact_for_proportional_loading():
    rng = np.random.default_rng(2)
    mx, my, mxy = (rng.normal(m, 20.0, (300, 50)) for m in (40.0, 10.0, 0.0))
    exact = wood_armer_envelopes(mx, my, mxy)
    bound = wood_armer_bound(_envelopes(mx, my, mxy))
    for key in ("mx_bottom", "my_bottom"):
        assert np.all(bound[f"wa_{key}"] >= exact[key] - 1e-12)
    for key in ("mx_top", "my_top"):
        assert np.all(bound[f"wa_{key}"] <= exact[key] + 1e-12)
    # One load pattern scaled in time (f >= 0) with m_y + |m_xy| >= 0: no branch change, every
    # maximum at the same instant, so the bound is the exact Wood-Armer envelope.
    f = np.linspace(0.0, 1.0, 50)[:, None]
    mx, my, mxy = (np.array(p) * f for p in ([60.0, 5.0, 1.0], [28.0, 9.0, 0.5],
                                              [7.0, -3.0, 0.0]))
    exact = wood_armer_envelopes(mx, my, mxy)
    bound = wood_armer_bound(_envelopes(mx, my, mxy))
    np.testing.assert_allclose(bound["wa_mx_bottom"], exact["mx_bottom"], rtol=0, atol=EXACT)
    np.testing.assert_allclose(bound["wa_my_bottom"], exact["my_bottom"], rtol=0, atol=EXACT)


def test_wood_armer_bound_on_a_real_crossing():
    # Exact Wood-Armer envelopes from the crossing's moment histories against the bound from its
    # stored (non-simultaneous) envelopes: the bound must hold everywhere, and at the node of
    # the largest bottom m_x* (where m_x and m_xy peak nearly together) stay within 5 %: measured
    # 0.13 % on this 1.5 m mesh and 3 % on the study's 0.5 m mesh. Elsewhere (near supports,
    # where m_x and m_xy peak at different instants) it over-estimates by up to ~8 kN m/m.
    model = build_model(PlateParams(n_x=6, n_y=6), TruckParams(), SolverParams(theta_step_deg=15))
    resp, _ = crossing_response(model, 0.0, 20.0, RoadParams(approach=20.0),
                                np.random.default_rng(1))
    bridge = model.system.bridge
    n = bridge.node_x.size
    comps = {c: resp.outputs[:, k * n : (k + 1) * n] / 1e3 for k, c in enumerate(bridge.components)}
    exact = wood_armer_envelopes(comps["mx"], comps["my"], comps["mxy"])
    env = envelopes_from_outputs(model, resp.outputs).nodes_frame()
    bound = wood_armer_bound(env)
    for key in exact:
        lower = key.endswith("top")
        diff = (exact[key] - bound[f"wa_{key}"]) if lower else (bound[f"wa_{key}"] - exact[key])
        assert np.all(diff >= -1e-9), key
    i = int(np.argmax(exact["mx_bottom"]))
    assert bound["wa_mx_bottom"][i] <= 1.05 * exact["mx_bottom"][i], (
        bound["wa_mx_bottom"][i], exact["mx_bottom"][i])


def test_design_moments_envelope_and_quantile_over_seeds():
    static, total = _hand_table()
    total = total.assign(my_max=1.0, my_min=-1.0)
    d = design_moments(total).sort_values("x")
    np.testing.assert_array_equal(d["mx_max"], [12.0, 46.0, 5.0])
    np.testing.assert_array_equal(d["mx_min"], [-3.0, -1.5, -4.0])
    # Per-seed bound, then the envelope over seeds: node 0 seeds give 12 + 3.3 and 11 + 3.
    assert d["wa_mx_bottom"].iloc[0] == pytest.approx(15.3, abs=EXACT)
    q = design_moments(total, quantile=0.9).sort_values("x")
    # 0.9-quantile of {12, 11} (linear) = 11.9; of the minima the 0.1-quantile of {-3, -2.5}.
    assert q["mx_max"].iloc[0] == pytest.approx(11.9, abs=EXACT)
    assert q["mx_min"].iloc[0] == pytest.approx(-2.95, abs=EXACT)


# --- on a real store --------------------------------------------------------------------------


def _smoke_config(speeds: list[float], seeds: int) -> dict:
    cfg = yaml.safe_load(SMOKE.read_text())
    cfg["grid"]["speeds"] = speeds
    cfg["seeds"] = seeds
    return cfg


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> Path:
    """The smoke campaign at two speeds, three seeds (coarse plate, a second or so)."""
    root = tmp_path_factory.mktemp("smoke") / "store"
    summary = api.launch(_smoke_config([15.0, 25.0], 3), jobs=1, store=root, progress=False)
    assert summary.ok
    return root


def test_stats_of_a_real_store(store):
    tables = compute_stats(store, n_boot=200)
    f = tables.factors
    assert set(f["speed"]) == {15.0, 25.0} and f["job_id"].nunique() == 6
    ok = f["fdaf"].notna()
    assert np.all(f.loc[ok, "fdaf"] >= f.loc[ok, "daf_ref"] - 1e-12)
    # m_n on theta = 0 is m_x and m_nt there is m_xy (equations (10)-(11)); the plane sweep runs
    # in float32 (planes.py: error < 1e-6 of the moment scale), hence 1e-5.
    for plane, env in (("mn_sag", "mx_sag"), ("mn_hog", "mx_hog"), ("mnt_pos", "mxy_pos")):
        a = f[(f["moment"] == plane) & (f["theta"] == 0.0)].sort_values("job_id")
        b = f[f["moment"] == env].sort_values("job_id")
        np.testing.assert_allclose(a["total_max"], b["total_max"], rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(a["fdaf"], b["fdaf"], rtol=1e-5)
    # The static reference is the static job's own maximum.
    st = api.open_store(store)
    s_env = st.envelopes(filters=[("kind", "==", "static")])
    assert f[f["moment"] == "mx_sag"]["static_max"].iloc[0] == s_env["mx_max"].max()
    s = tables.summary
    assert set(s["n"]) == {3}
    assert {"S1", "S2", "H1", "H2", "T1", "T2"} <= set(tables.critical["label"])
    # Design moments: envelopes over the seeds of the stored totals; S1 of the design planes is
    # the largest design m_n over the deck and theta.
    t_env = st.envelopes(filters=[("kind", "==", "total")])
    design = tables.design
    for speed in (15.0, 25.0):
        d, t = design[design["speed"] == speed], t_env[t_env["speed"] == speed]
        assert d["mx_max"].max() == t["mx_max"].max() and d["mxy_min"].min() == t["mxy_min"].min()
        crit = tables.design_critical
        s1 = crit[(crit["speed"] == speed) & (crit["label"] == "S1")]["value"].iloc[0]
        assert s1 == d["mn_max"].max()
    assert (store / "stats" / "summary.parquet").is_file()


def test_stats_are_recomputed_when_jobs_are_added(tmp_path):
    root = tmp_path / "store"
    api.launch(_smoke_config([20.0], 2), jobs=1, store=root, progress=False)
    first = load_stats(root, n_boot=100)
    assert stats_current(root)
    assert load_stats(root).key == first.key  # read back, parameters from the stored manifest
    api.launch(_smoke_config([20.0], 2), jobs=1, seeds=3, store=root, progress=False)
    assert not stats_current(root)
    again = load_stats(root)
    assert again.key != first.key and set(again.summary["n"]) == {3}
    assert stats_current(root)
    reread = pd.read_parquet(root / "stats" / "factors.parquet")
    assert len(reread) == len(again.factors)
