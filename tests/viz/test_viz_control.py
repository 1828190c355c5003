"""Figures of stiffness control: the reach picture and the path plot."""

from __future__ import annotations

import numpy as np
import pytest

import vsmlab
from vsmlab.analysis import configure, stiffness_envelope
from vsmlab.errors import InputError
from vsmlab.viz import path_figure, reach_figure


def test_reach_figure_draws_both_envelopes_and_the_samples():
    mech = vsmlab.design("4R^RR", r=0.4, l=0.4, e=0.5)
    env = stiffness_envelope(configure(mech, [[0.1, 0.0]], (1, 1, 1, 1)), directions=24)
    fig = reach_figure(env, mechanism=mech, solution=(1, 1, 1, 1))
    ax, bx = fig.axes
    gids = {line.get_gid() for line in ax.lines} | {c.get_gid() for c in ax.collections}
    assert {"reach-outer", "reach-inner", "reach-samples"} <= gids
    outer = next(line for line in ax.lines if line.get_gid() == "reach-outer").get_xydata()
    inner = next(line for line in ax.lines if line.get_gid() == "reach-inner").get_xydata()
    assert np.allclose(outer[0], outer[-1]) and np.allclose(inner[0], inner[-1])  # closed curves
    assert {"kdir-max", "kdir-min"} <= {line.get_gid() for line in bx.lines}
    assert "4R^RR" in fig._suptitle.get_text()


def test_reach_figure_bad_input():
    mech = vsmlab.design("4R^RR")
    env = stiffness_envelope(configure(mech, [[3.0, 3.0]], (1, 1, 1, 1)), directions=4)
    with pytest.raises(InputError, match="no reachable stiffness"):
        reach_figure(env)
    with pytest.raises(InputError, match="StiffnessEnvelope"):
        reach_figure(object())


def test_path_figure_panels():
    s = np.linspace(0, 1, 10)
    fig = path_figure(s, np.c_[s, -s], ["m1", "m2"], s[:, None] + 1, s[:, None] + 1.1, target_label="ln det K_x",
                      jumps=s > 0.85, reachable=s < 0.5, title="t")
    ax, bx = fig.axes
    texts = [t.get_text() for t in ax.get_legend().get_texts()]
    assert texts == ["m1", "m2", "solution jumps (2)"]  # the red jump lines are in the legend
    assert any("not reachable" in t.get_text() for t in bx.get_legend().get_texts())
    assert "solution jumps (2)" in [t.get_text() for t in bx.get_legend().get_texts()]
    assert bx.get_ylabel() == r"$\ln\det K_x$"  # not "stiffness" when ln det is plotted
    fig.canvas.draw()
    for a in (ax, bx):  # the legends sit beside the panels, over no data
        assert a.get_legend().get_window_extent().x0 >= a.get_window_extent().x1
    k = path_figure(s, np.c_[s, -s], ["m1", "m2"], np.c_[s, s, s], np.c_[s, s, s], target_label="kxx, kxy, kyy")
    assert "K_x" in k.axes[1].get_ylabel() and "solution jumps" not in str(
        [t.get_text() for t in k.axes[0].get_legend().get_texts()])
    with pytest.raises(InputError):
        path_figure(s, np.c_[s, -s][:3], ["m1", "m2"], s, s, target_label="x")
