"""Figures: the shared style and helpers (:mod:`swimlib.plots.core`) and the notebooks' figures, one module per
stage: :mod:`~swimlib.plots.markers` (01), :mod:`~swimlib.plots.kinematics` (02), :mod:`~swimlib.plots.hydro` (03),
:mod:`~swimlib.plots.loads` (04); :mod:`~swimlib.plots.simulation` (05, free swimming) and
:mod:`~swimlib.plots.uncertainty` (06) are imported where used (they load the simulator and the study)."""
from swimlib.plots.core import (COLOURS, CYCLE_XLABEL, DEFAULT_SEGMENTS, LABELS, LINESTYLES, OTHER_COLOURS,  # noqa: F401
                                RC_PARAMS, apply_style, cycle_plot, legend_above, lower_limb_figure, save_figure,
                                show, side_of, stick_animation, stick_figure, style, unlabelled_axes)
from swimlib.plots import hydro, kinematics, loads, markers  # noqa: F401,E402
