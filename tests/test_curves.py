"""Speed and entrainment curves (taga_mj.studies.curves): the ranges read off a grid, and one
point of each curve run as the analysis runs it."""

from taga_mj.studies import curves as C


def test_ranges_are_the_contiguous_runs():
    xs = [1, 2, 3, 4, 5, 6, 7]
    assert C._ranges(xs, [0, 1, 1, 0, 1, 0, 1]) == [[2, 3], [5, 5], [7, 7]]
    assert C._ranges(xs, [0] * 7) == []
    assert C._ranges(xs, [1] * 7) == [[1, 7]]


def test_one_point_of_each_curve(monkeypatch):
    monkeypatch.setattr(C, "DURATION", 8.0)
    s = C._speed(6.0)                   # u0 held at its value: the default gait
    assert s["status"] == "walking" and 0.95 < s["speed_mps"] < 0.99     # 60 s: 0.9706
    e = C._entrain(1.10)
    assert e["status"] == "walking" and e["input_period_s"] == 1.10
