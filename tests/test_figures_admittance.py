"""Fig. 15 plots the force in the unit its axis names."""

import numpy as np

from admittance_bench.report.figures_admittance import fig15_force


def test_fig15_plots_newtons_where_the_series_has_them_and_says_so_otherwise():
    t = np.arange(5.0)
    full_loop = {"lqr": {"time": t, "force": t / 1000.0, "force_N": t}}  # 1000 N per unit
    ax = fig15_force(full_loop).axes[0]
    assert ax.get_ylabel() == "force [N]"
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), t)
    ax = fig15_force({"lqr": {"time": t, "force": t / 1000.0}}).axes[0]  # model level
    assert ax.get_ylabel() == "force [eq. (76) units]"
    np.testing.assert_array_equal(ax.lines[0].get_ydata(), t / 1000.0)
