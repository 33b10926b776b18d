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


def test_numpy_values_are_shown_as_plain_numbers():
    import numpy as np

    e = errors.InvalidArgumentError("ee_target_m", [np.float64(400.0), np.float64(2.5)], "a reachable point")
    assert "ee_target_m=[400.0, 2.5] is not allowed" in str(e)
    e = errors.InvalidArgumentError("q", np.array([1.0, np.nan]), "finite numbers")
    assert "q=[1.0, nan]" in str(e)
    assert errors.InvalidArgumentError("n", (np.int64(3),), "x").value == (np.int64(3),)  # kept as given
    from collections import namedtuple

    pair = namedtuple("pair", "a b")(np.float64(1.5), 2)
    assert "p=(1.5, 2) is not allowed" in str(errors.InvalidArgumentError("p", pair, "x"))


def test_errors_cross_a_process_boundary_whole():
    """Pickled (as a worker or child process sends them) and back: same class, message, attributes."""
    import pickle

    import numpy as np

    raised = [
        errors.InvalidArgumentError("--knots", -1, "a whole number >= 1"),
        errors.ShapeError("q0", (3,), "(7,)"),
        errors.NonFiniteError("v0", [2, 5]),
        errors.JointNumberError("--passive", 9, 7),
        errors.RobotFileError("/no/such.toml", "it does not exist"),
        errors.FrameNotFoundError("tool", ["base", "ee"]),
        errors.UnknownScenarioError("nope", ["track-ee", "pd-regulate"]),
        errors.TimeSpanError("t_span", 2.0, 1.0),
        errors.InvalidMassError("mass", np.float64(-1.0)),
    ]
    for err in raised:
        back = pickle.loads(pickle.dumps(err))
        assert type(back) is type(err)
        assert str(back) == str(err) and back.args == err.args
        assert set(vars(back)) == set(vars(err))
        for name, value in vars(err).items():
            assert np.array_equal(vars(back)[name], value) or vars(back)[name] == value, name


def test_a_scenario_error_for_a_key_names_it():
    err = errors.ScenarioError.for_key("a.toml", "detect.rate_hz", "expected a rate > 0 Hz, got 0")
    assert str(err) == "scenario a.toml: key 'detect.rate_hz': expected a rate > 0 Hz, got 0"
    assert (err.key, err.reason) == ("detect.rate_hz", "expected a rate > 0 Hz, got 0")
    assert isinstance(err, errors.FsjfError) and isinstance(err, ValueError)
