"""One hierarchy; every class names the bad value and what is allowed."""

from __future__ import annotations

import fsjf.errors as errors


def test_every_error_is_an_fsjf_error():
    classes = [getattr(errors, n) for n in dir(errors) if n.endswith("Error")]
    assert len(classes) >= 8
    for cls in classes:
        assert issubclass(cls, errors.FsjfError)


def test_messages_name_value_and_choices():
    e = errors.JointNumberError("--passive", 8, 7)
    assert "8" in str(e) and "1..7" in str(e) and isinstance(e, ValueError)
    e = errors.FrameNotFoundError("tool", ["ee", "base"])
    assert str(e) == "frame 'tool' is not in the model; frames: ee, base"
    e = errors.RobotFileError("/x.urdf", "no such file")
    assert "/x.urdf" in str(e) and isinstance(e, OSError)
