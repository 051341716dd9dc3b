"""The compass search that ``tune --sampler compass`` runs (pure: no Drake, no cluster)."""

import numpy as np
import pytest

from satrise_drake.studies.tune import compass_search


def _counting(f):
    calls = []

    def evaluate(points):
        calls.append(len(points))
        return [f(p) for p in points]

    return evaluate, calls


def test_the_path_of_a_one_dimensional_search_by_hand():
    # f = (x - 0.3)^2 on [-1, 1] from -1, step 1: 0 improves; 1 and -1 do not, step 0.5;
    # 0.5 improves; 1 and 0 do not, step 0.25; 0.75 does not, 0.25 improves; ...
    evaluate, _ = _counting(lambda x: float((x[0] - 0.3) ** 2))
    tried = compass_search(evaluate, [-1.0], [-1.0], [1.0], evaluations=9, batch=1)
    assert [float(x[0]) for x, _ in tried] == [-1.0, 0.0, 1.0, -1.0, 0.5, 1.0, 0.0, 0.75, 0.25]
    assert [v for _, v in tried] == pytest.approx([1.69, 0.09, 0.49, 1.69, 0.04, 0.49, 0.09,
                                                   0.2025, 0.0025])


def test_a_corner_optimum_is_reached_exactly_and_clipped_points_are_not_tried():
    # The shipped PID's situation: the minimum is the box's upper corner.
    lower, upper = np.full(3, -4.0), np.zeros(3)
    evaluate, _ = _counting(lambda x: float(np.sum(np.exp(-x))))
    tried = compass_search(evaluate, np.full(3, -0.7), lower, upper, evaluations=100, batch=1)
    best = min(tried, key=lambda t: t[1])[0]
    np.testing.assert_array_equal(best, np.zeros(3))
    assert all(np.all((x >= lower) & (x <= upper)) for x, _ in tried)
    # From the corner, +step along any axis is clipped back onto x and never evaluated.
    at_corner = [i for i, (x, _) in enumerate(tried) if np.all(x == 0)]
    assert len(at_corner) == 1
    assert all(np.any(x < 0) for x, _ in tried[at_corner[0] + 1:])


@pytest.mark.parametrize("batch", [2, 3, 7])
def test_the_path_and_count_do_not_depend_on_the_batch(batch):
    rng = np.random.default_rng(4)
    a = rng.normal(size=(5, 5))
    hessian, centre = a @ a.T + np.eye(5), rng.uniform(-1, 1, 5)

    def f(x):
        d = x - centre
        return float(d @ hessian @ d)

    lower, upper, x0 = -np.ones(5), np.ones(5), np.full(5, 0.9)
    one, _ = _counting(f)
    many, calls = _counting(f)
    serial = compass_search(one, x0, lower, upper, evaluations=40, batch=1)
    parallel = compass_search(many, x0, lower, upper, evaluations=40, batch=batch)
    assert len(serial) == len(parallel) == 40
    for (x1, v1), (x2, v2) in zip(serial, parallel):
        np.testing.assert_array_equal(x1, x2)
        assert v1 == v2
    assert max(calls) == 2  # at most the two points of one coordinate at a time
    assert sum(calls) > 40  # some second points were evaluated, then dropped uncounted


def test_on_try_sees_every_counted_point_in_order():
    seen = []
    evaluate, _ = _counting(lambda x: float(abs(x[0] - 0.1)))
    tried = compass_search(evaluate, [0.0], [-1.0], [1.0], evaluations=6, batch=2,
                           on_try=lambda x, v: seen.append((float(x[0]), v)))
    assert seen == [(float(x[0]), v) for x, v in tried] and len(seen) == 6
