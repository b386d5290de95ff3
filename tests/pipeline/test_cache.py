from hqts.pipeline.cache import RouteCache


def test_cache_keys_by_set_and_keeps_the_better_route() -> None:
    c = RouteCache()
    assert c.get([1, 2, 3]) is None
    c.put([1, 2, 3], 30.0, feasible=False)
    c.put([3, 2, 1], 40.0, feasible=True)  # feasible beats shorter-but-infeasible
    hit = c.get([2, 3, 1])
    assert hit is not None and hit.route == (3, 2, 1) and hit.feasible
    c.put([2, 1, 3], 50.0, feasible=True)  # longer: ignored
    assert c.get([1, 2, 3]).distance == 40.0  # type: ignore[union-attr]
    assert c.hits == 2 and c.misses == 1 and len(c) == 1
