"""Campaign statistics and samplers against independent truth: the Clopper-Pearson bounds
against exact binomial tail sums (math.comb) and their closed forms, each distribution
against its analytic CDF (math.erf, written here) by a goodness-of-fit test at a fixed seed."""

import math

import numpy as np
import pytest
from scipy import stats as sps

from verifier.requirements.distributions import parse_distribution, unit_samples
from verifier.requirements.statistics import clopper_pearson, margin_percentiles, \
    rank_correlations
from verifier.yamlfile import load_yaml_text


def _tail_ge(k, n, p):   # P(X >= k), X ~ Binomial(n, p)
    return sum(math.comb(n, j) * p ** j * (1 - p) ** (n - j) for j in range(k, n + 1))


def _tail_le(k, n, p):
    return sum(math.comb(n, j) * p ** j * (1 - p) ** (n - j) for j in range(0, k + 1))


@pytest.mark.parametrize("k,n,conf", [(7, 10, 0.95), (95, 100, 0.95), (48, 50, 0.9),
                                      (1, 20, 0.99), (299, 300, 0.95)])
def test_clopper_pearson_bounds_are_the_exact_binomial_tails(k, n, conf):
    iv = clopper_pearson(k, n, conf)
    a = (1 - conf) / 2
    assert iv.estimate == k / n and iv.low < k / n < iv.high
    assert _tail_ge(k, n, iv.low) == pytest.approx(a, rel=1e-6)
    assert _tail_le(k, n, iv.high) == pytest.approx(a, rel=1e-6)


def test_clopper_pearson_closed_forms_at_all_and_none_passing():
    # k = n: low = (alpha/2)^(1/n); k = 0: high = 1 - (alpha/2)^(1/n)
    for n in (10, 72, 100, 367):
        iv = clopper_pearson(n, n, 0.95)
        assert iv.low == pytest.approx(0.025 ** (1 / n), rel=1e-9) and iv.high == 1.0
        iv0 = clopper_pearson(0, n, 0.95)
        assert iv0.low == 0.0 and iv0.high == pytest.approx(1 - 0.025 ** (1 / n), rel=1e-9)
    # the textbook value: 10/10 at 95 % -> [0.6915, 1]
    assert clopper_pearson(10, 10, 0.95).low == pytest.approx(0.69150, abs=5e-6)
    # n >= ln(0.025) / ln(0.99) = 367.04: 368 passes are the fewest that show p >= 0.99 at
    # 95 % two-sided, 367 are not enough
    assert clopper_pearson(368, 368, 0.95).low >= 0.99 > clopper_pearson(367, 367, 0.95).low


def _dist(text, unit="kg", nominal=0.5):
    node = load_yaml_text(f"d: {text}\n", "t.yaml")
    return parse_distribution(node, "d", node.value["d"], unit, nominal)


def _phi(x):
    return 0.5 * (1 + math.erf(x / math.sqrt(2)))


N = 4000


@pytest.mark.parametrize("sampler", ["random", "latin-hypercube", "sobol"])
def test_normal_relative_std_goodness_of_fit(sampler):
    d = _dist("{normal: {std: 5 %}}")          # nominal 0.5 kg -> N(0.5, 0.025)
    x = d.sample(unit_samples(sampler, N, 1, 11)[:, 0])
    p = sps.kstest(x, lambda v: np.vectorize(lambda t: _phi((t - 0.5) / 0.025))(v)).pvalue
    assert p > 0.01


def test_truncated_normal_goodness_of_fit():
    d = _dist("{truncated-normal: {mean: 0.5 kg, std: 0.1 kg, low: -10 %, high: 0.6 kg}}")
    x = d.sample(unit_samples("random", N, 1, 3)[:, 0])
    lo, hi = 0.45, 0.6
    z = _phi((lo - 0.5) / 0.1), _phi((hi - 0.5) / 0.1)

    def cdf(t):
        t = np.clip(t, lo, hi)
        return (np.vectorize(lambda s: _phi((s - 0.5) / 0.1))(t) - z[0]) / (z[1] - z[0])
    assert x.min() >= lo and x.max() <= hi
    assert sps.kstest(x, cdf).pvalue > 0.01


def test_uniform_relative_bounds_goodness_of_fit():
    d = _dist("{uniform: {low: -20 %, high: +20 %}}")      # U(0.4, 0.6)
    x = d.sample(unit_samples("random", N, 1, 5)[:, 0])
    assert sps.kstest(x, lambda t: np.clip((t - 0.4) / 0.2, 0, 1)).pvalue > 0.01


def test_log_normal_goodness_of_fit():
    d = _dist("{log-normal: {median: 2 g, sigma: 0.3}}")    # ln x ~ N(ln 0.002, 0.3)
    x = d.sample(unit_samples("random", N, 1, 9)[:, 0])
    cdf = np.vectorize(lambda t: _phi((math.log(t) - math.log(0.002)) / 0.3))
    assert sps.kstest(x, cdf).pvalue > 0.01


def test_choice_with_weights_chi_square():
    d = _dist("{choice: {values: [0.4 kg, 500 g, 0.6 kg], weights: [1, 2, 1]}}")
    x = d.sample(unit_samples("random", N, 1, 13)[:, 0])
    counts = [int(np.sum(np.isclose(x, v))) for v in (0.4, 0.5, 0.6)]
    assert sum(counts) == N
    assert sps.chisquare(counts, [N / 4, N / 2, N / 4]).pvalue > 0.01


def test_integers_inclusive_chi_square():
    d = _dist("{integers: {low: 1, high: 6}}", unit=None, nominal=1)
    x = d.sample(unit_samples("random", 6000, 1, 17)[:, 0])
    counts = [int(np.sum(x == k)) for k in range(1, 7)]
    assert sum(counts) == 6000 and x.min() == 1 and x.max() == 6
    assert sps.chisquare(counts).pvalue > 0.01


def test_samplers_are_reproducible_and_random_is_a_prefix():
    for s in ("random", "latin-hypercube", "sobol"):
        assert np.array_equal(unit_samples(s, 16, 3, 7), unit_samples(s, 16, 3, 7))
    assert np.array_equal(unit_samples("random", 8, 2, 7), unit_samples("random", 16, 2, 7)[:8])
    assert np.array_equal(unit_samples("sobol", 8, 2, 7), unit_samples("sobol", 16, 2, 7)[:8])
    # a Latin hypercube has exactly one point in each of the n strata of every axis
    u = unit_samples("latin-hypercube", 20, 3, 1)
    for j in range(3):
        assert sorted(np.floor(u[:, j] * 20).astype(int)) == list(range(20))


def test_percentiles_and_rank_correlation():
    margins = [5.0, None, 1.0, 3.0, 2.0]
    pc = margin_percentiles(margins)
    assert pc["min"] is None and pc["p50"] == 2.0
    x = np.array([10.0, 0.0, 2.0, 7.0, 4.0])   # margin grows with x; the failure at x = 0
    ranked = rank_correlations({"a": x, "b": np.ones(5)}, margins)
    assert ranked[0] == ("a", pytest.approx(1.0)) and ranked[1] == ("b", 0.0)
