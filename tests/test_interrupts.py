"""Deferred Ctrl-C: recorded inside the block, delivered at ``deliver()`` or on leaving it,
the previous handler restored; nothing done outside the main thread."""

from __future__ import annotations

import signal
import threading

import pytest

from fsjf.interrupts import DeferredInterrupts


def test_sigint_is_deferred_inside_and_raised_on_leaving():
    before = signal.getsignal(signal.SIGINT)
    reached = []
    with pytest.raises(KeyboardInterrupt):
        with DeferredInterrupts() as interrupts:
            assert interrupts.active and signal.getsignal(signal.SIGINT) is not before
            signal.raise_signal(signal.SIGINT)  # the handler runs here: it must not raise
            reached.append("after the signal")
            assert interrupts.pending == [signal.SIGINT]
    assert reached == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is before
    assert not interrupts.active and interrupts.pending == []


def test_deliver_raises_between_calls_and_the_block_still_restores():
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt):
        with DeferredInterrupts() as interrupts:
            interrupts.deliver()  # nothing pending: a no-op
            signal.raise_signal(signal.SIGINT)
            signal.raise_signal(signal.SIGINT)  # a second Ctrl-C is merged into the first
            assert interrupts.pending == [signal.SIGINT]
            interrupts.deliver()
            pytest.fail("deliver() returned with a signal pending")
    assert signal.getsignal(signal.SIGINT) is before


def test_a_block_without_a_signal_changes_nothing():
    before = signal.getsignal(signal.SIGINT)
    with DeferredInterrupts() as interrupts:
        value = 41 + 1
    assert value == 42 and interrupts.pending == []
    assert signal.getsignal(signal.SIGINT) is before


def test_an_exception_leaving_the_block_gives_way_to_the_interrupt():
    with pytest.raises(KeyboardInterrupt) as caught:
        with DeferredInterrupts():
            signal.raise_signal(signal.SIGINT)
            raise ValueError("the solve failed too")
    assert isinstance(caught.value.__context__, ValueError)


def test_an_interrupt_already_leaving_is_not_raised_twice():
    before = signal.getsignal(signal.SIGINT)
    with pytest.raises(KeyboardInterrupt) as caught:
        with DeferredInterrupts():
            signal.raise_signal(signal.SIGINT)
            raise KeyboardInterrupt("the caller's own")
    assert str(caught.value) == "the caller's own" and caught.value.__context__ is None
    assert signal.getsignal(signal.SIGINT) is before


def test_blocks_nest_and_the_outer_one_delivers():
    seen = []
    with pytest.raises(KeyboardInterrupt):
        with DeferredInterrupts() as outer:
            with DeferredInterrupts() as inner:
                signal.raise_signal(signal.SIGINT)
            seen.append("inner block left without raising")
            assert inner.pending == [] and outer.pending == [signal.SIGINT]
    assert seen == ["inner block left without raising"]


def test_the_previous_handler_is_the_one_delivered_to():
    calls = []
    old = signal.signal(signal.SIGINT, lambda signum, frame: calls.append(signum))
    try:
        with DeferredInterrupts():
            signal.raise_signal(signal.SIGINT)
            assert calls == []
        assert calls == [signal.SIGINT]
    finally:
        signal.signal(signal.SIGINT, old)


def test_an_ignored_signal_is_left_alone():
    old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with DeferredInterrupts() as interrupts:
            assert not interrupts.active and signal.getsignal(signal.SIGINT) == signal.SIG_IGN
            signal.raise_signal(signal.SIGINT)
        assert interrupts.pending == []
    finally:
        signal.signal(signal.SIGINT, old)


def test_other_threads_leave_the_handlers_alone():
    before = signal.getsignal(signal.SIGINT)
    seen = {}

    def work():
        try:
            with DeferredInterrupts() as interrupts:
                seen["active"] = interrupts.active
                seen["handler"] = signal.getsignal(signal.SIGINT)
                interrupts.deliver()
            seen["left"] = True
        except BaseException as exc:  # noqa: BLE001 - reported to the main thread
            seen["error"] = exc

    thread = threading.Thread(target=work)
    thread.start()
    thread.join()
    assert seen == {"active": False, "handler": before, "left": True}
    assert signal.getsignal(signal.SIGINT) is before


def test_sigterm_is_deferred_only_when_asked():
    before = signal.getsignal(signal.SIGTERM)
    with DeferredInterrupts() as interrupts:
        assert signal.getsignal(signal.SIGTERM) is before
    seen = []
    old = signal.signal(signal.SIGTERM, lambda signum, frame: seen.append(signum))
    try:
        with DeferredInterrupts(signals=(signal.SIGTERM,)) as interrupts:
            signal.raise_signal(signal.SIGTERM)
            assert interrupts.pending == [signal.SIGTERM] and seen == []
        assert seen == [signal.SIGTERM]
    finally:
        signal.signal(signal.SIGTERM, old)
