"""Simulated runs as comparable frames, to check that a seed reproduces a run exactly."""

from controller.framelog import frame_to_dict
from controller.simulate import simulate


def comparable(frames) -> list[dict]:
    """Frames minus what depends on the machine's speed (wall-clock latencies and solve times)."""
    out = []
    for f in frames:
        d = frame_to_dict(f)
        d.pop("latency_ms")
        if d["debug"] is not None:
            d["debug"].pop("solve_ms")
        out.append(d)
    return out


def recorded(strategy: str, **simulate_args) -> list[dict]:
    """The comparable frames of one ``simulate(strategy, **simulate_args)`` run."""
    frames = []
    simulate(strategy, subscribers=[frames.append], **simulate_args)
    return comparable(frames)


def assert_reproducible(run, seed: int, other_seed: int, *, more_than: int) -> None:
    """``run(seed)`` records more than ``more_than`` frames, the same ones twice, and others for ``other_seed``."""
    first = run(seed)
    assert len(first) > more_than
    assert first == run(seed)
    assert first != run(other_seed)
