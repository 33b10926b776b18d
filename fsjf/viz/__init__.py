"""Meshcat views of fsjf results: the arm, its passive joints, the ee frame and path, the CoM.

One module per concept; every public name is re-exported here, so ``from fsjf.viz import
write_replay_html`` and ``fsjf.viz.LiveViewer`` keep working:

- :mod:`fsjf.viz.replay_data`: result files (``.npz`` of :func:`fsjf.sim.simulate.save_result`,
  read without unpickling), :func:`robot_for_result`, :func:`resample`;
- :mod:`fsjf.viz.stored_urdf`: :func:`robot_from_stored_urdf`, a result's robot rebuilt
  from the URDF text it stores (its file gone);
- :mod:`fsjf.viz.scene`: :class:`ArmScene` (what is drawn, in which colours, and the camera);
- :mod:`fsjf.viz.page`: :func:`write_replay_html`, a self-contained HTML page that plays
  from ``file://`` with no network (``#t=12.5`` opens paused there, ``#legend=0`` hides the
  legend);
- :mod:`fsjf.viz.live`: :class:`LiveViewer` + :func:`play`, meshcat's server bound to
  127.0.0.1 only, in a child process that never outlives its parent.

``python -m fsjf.viz`` is that child (a loopback meshcat server); people use ``fsjf view``.
"""

from __future__ import annotations

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.viz``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = exports_by_module(
    {
        "fsjf.viz.live": ("LiveViewer", "play", "serve_loopback"),
        "fsjf.viz.page": ("replay_html", "write_replay_html"),
        "fsjf.viz.replay_data": (
            "ReplayData",
            "as_replay",
            "check_fits",
            "load_replay",
            "resample",
            "robot_for_result",
        ),
        "fsjf.viz.scene": (
            "BACKGROUND_BOTTOM_RGB",
            "BACKGROUND_TOP_RGB",
            "CAMERA_FOV_DEG",
            "COM_RADIUS_M",
            "COM_RGB",
            "DESIRED_PATH_RGB",
            "EE_PATH_RGB",
            "LOCKED_JOINT_RGBA",
            "PASSIVE_JOINT_RGBA",
            "PASSIVE_LINK_RGBA",
            "TRIAD_SCALE_M",
            "ArmScene",
            "ViewerError",
            "camera_position",
        ),
        "fsjf.viz.stored_urdf": ("REBUILT_NOTE", "robot_from_stored_urdf"),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
