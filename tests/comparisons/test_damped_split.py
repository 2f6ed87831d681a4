"""The split by cause under pulses as presses make them (docs/results.md, "Real pulses: the split
against the decrement"): a damped train's one pulse is its first hump (one period at the same
decrement), a trace's is the trace cut at the end of its first hump; the parts add up; a damped
train comes to rest; as the later humps vanish the train is its own first hump (no recompaction);
what the later humps add, against the decrement, on the default scene, the Fig. 3 thin layer and a
thick shell. Small meshes (a few elements across the layer): the signs and orders the tests
assert hold there as on the fine meshes of docs/results.md."""
import dataclasses

import numpy as np
import pytest

from comparisons.crosscheck import causes, runs
from helpers import make_fem_scene

#: The default scene, the paper's Fig. 3 thin layer (AM, 0.2 GPa, 20 us, r_m/R0 0.95, R_c0/R0 1.1)
#: and a thick shell (R_c0/R0 3).
SCENES = {"default": {}, "Fig. 3 thin layer": dict(p_m=0.2e9, T=20e-6, r_m=9.5e-3),
          "thick shell": dict(R_c0=30e-3)}


def parts_sum(sp):
    return sum(v for v, _ in sp.parts().values())


def quick(decrement=1.0, cycles=None, finest=16, **kw):
    extra = {} if cycles is None else {"cycles": cycles}
    scene = make_fem_scene(decrement=decrement, **extra, **kw)
    return causes.split(scene, levels=2, finest=finest, quick=True)


def test_a_damped_trains_parts_add_up_its_one_pulse_is_its_first_hump_and_it_ends_at_rest():
    sp = causes.split(make_fem_scene(decrement=0.5), levels=2, finest=16)
    assert sp.stiff is not None and all(v is not None for v, _ in sp.parts().values())
    assert parts_sum(sp) == pytest.approx(sp.rel_diff, abs=1e-15)
    # the one pulse: one period at the same decrement, not the paper's undamped hump
    assert sp.one.scene.pulse == dataclasses.replace(sp.scene.pulse, cycles=1)
    assert sp.one.scene.pulse.decrement == 0.5
    # the damped train, and so the split, ends by rest on every mesh (never `recompacting`)
    assert all(r["ended_by"] == "rest" for r in sp.train.rows)
    assert not any("not come to rest" in n or "recompacting" in n for n in sp.notes), sp.notes


@pytest.mark.parametrize("name", SCENES)
def test_as_the_later_humps_vanish_a_damped_train_is_its_own_first_hump(name):
    """decrement -> 0 does not reproduce the paper's one hump (the whole pulse vanishes with the
    spec's envelope, docs/notes-on-the-spec.md), but the train its own first hump: the
    recompaction part vanishes; and it is exactly 0 for one period."""
    one = quick(cycles=1, **SCENES[name])
    assert one.one is one.train and one.parts()["recompaction"] == (0.0, 0.0)
    for d in (1e-3, 0.05):
        sp = quick(d, **SCENES[name])
        r, _ = sp.parts()["recompaction"]
        assert abs(r) < 1e-4, (name, d, r)  # measured at most 2e-5
        assert all(x["ended_by"] == "rest" for x in sp.train.rows)


@pytest.mark.parametrize("name", SCENES)
def test_what_the_later_humps_add_against_the_decrement(name):
    """Measured (docs/results.md, "Real pulses"): the FE's density under the train grows with
    the decrement, and the later humps never take density away (the FE train at least its one
    pulse). The recompaction part, a difference of relative differences, is not monotone up to
    1 (near 1 a damped train, run to rest, recompacts beyond the endless train's value at its
    `recompacting` end): on the default scene and the thin layer it grows from 0 over the low
    decrements, below the endless train's; on the thick shell it is negative there, because the
    lumped model's own compaction, carried past the first hump by the shell's inertia, gains more
    from the second hump than the FE does."""
    kw = SCENES[name]
    splits = {d: quick(d, **kw) for d in (0.3, 0.5, 1.0)}
    fem_train = [splits[d].train.value for d in (0.3, 0.5, 1.0)]
    assert all(np.diff(fem_train) > 0), fem_train
    for d, sp in splits.items():
        assert sp.train.value >= sp.one.value - (sp.train.error + sp.one.error), (d, sp.train.value,
                                                                                   sp.one.value)
        r, _ = sp.parts()["recompaction"]
        assert r + sp.one_pulse_rel_diff == pytest.approx(sp.rel_diff, abs=1e-15)
    r = {d: sp.parts()["recompaction"][0] for d, sp in splits.items()}
    if name == "thick shell":
        assert r[0.3] < 0 and r[0.5] < r[0.3] and r[1.0] > 0.02, r
        for d in (0.3, 0.5):
            sp = splits[d]
            assert sp.lumped.rho_end > sp.lumped_one.rho_end * (1 + 1e-3)  # the lumped model's second hump
            assert sp.lumped.stops == 1  # one motion, carried past the first hump
    else:
        assert 0 < r[0.3] < r[0.5] < r[1.0], r
        assert all(splits[d].lumped.rho_end == splits[d].lumped_one.rho_end for d in (0.3, 0.5))


def test_the_one_pulse_of_a_trace_is_the_trace_cut_at_its_first_hump():
    """A pressure table of a damped sin^2 train (400 points a period over 8 periods): its one
    pulse is the table up to its first zero at T, which gives the damped train's split."""
    from fem.settings import scene_from_dict
    from lumped.pulse import pressures

    sin2 = make_fem_scene(decrement=0.5)
    T, p_m = sin2.pulse.period, sin2.pulse.amplitude
    t = np.linspace(0.0, 8 * T, 8 * 400 + 1)
    d = sin2.to_dict()
    d["pulse"] = {"shape": "table", "time": t.tolist(),
                  "pressure": (p_m * np.sin(np.pi * t / T) ** 2 * 0.5 ** (t / T)).tolist()}
    table = scene_from_dict(d)
    one = runs.one_pulse(table)
    assert one.pulse.shape == "table" and one.pulse.trace.time.size == 401
    assert one.pulse.period == table.pulse.period
    probe = np.linspace(0.0, 1.5 * T, 3001)
    inside = probe < T  # the same pressure up to the cut, 0 from it on (0 after a trace's last point)
    assert np.array_equal(pressures(probe[inside], one.pulse.load()),
                          pressures(probe[inside], table.pulse.load()))
    assert not pressures(probe[~inside], one.pulse.load()).any()
    a, b = (causes.split(s, levels=2, finest=16, quick=True) for s in (sin2, table))
    ra, rb = a.parts()["recompaction"][0], b.parts()["recompaction"][0]
    assert ra > 1e-3 and rb == pytest.approx(ra, abs=2e-5)  # the sampling's own difference
