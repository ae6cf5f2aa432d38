"""The command line."""

import json

from tennis2d.cli import main


def test_evaluate_json(capsys):
    from tennis2d.machine import cpu_model

    argv = ["evaluate", "counter", "--policy", "random", "--episodes", "5", "--json"]
    assert main([*argv, "--dynamics", "extrapolation"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["task"] == "counter" and out["episodes"] == 5 and 0.0 <= out["HR"] <= 100.0
    # a file to quote: what played, under which dynamics, on which CPU
    assert out["dynamics"] == "extrapolation" and out["cpu_model"] == cpu_model() != ""


def test_evaluate_table(capsys):
    assert main(["evaluate", "rally", "--policy", "random", "--episodes", "2"]) == 0
    assert "Average Hits" in capsys.readouterr().out


def test_evaluate_does_not_depend_on_the_worker_count(capsys):
    """Each episode's reference policy is seeded by the episode's seed, so two processes play
    exactly the episodes one plays (the serve heuristic plans with its own random stream)."""
    outputs = []
    for workers in ("1", "2"):
        for task, policy in (("counter", "random"), ("serve", "heuristic")):
            argv = ["evaluate", task, "--policy", policy, "--episodes", "3", "--json"]
            assert main([*argv, "--workers", workers]) == 0
            outputs.append(json.loads(capsys.readouterr().out))
    assert outputs[:2] == outputs[2:]
    assert outputs[1]["SR"] > 50.0  # the heuristic plays in the workers too
    assert main(["evaluate", "serve", "--episodes", "2", "--workers", "0"]) == 2
    assert "workers must be >= 1" in capsys.readouterr().err


def test_record_gif_and_mp4(tmp_path):
    gif, mp4 = tmp_path / "serve.gif", tmp_path / "serve.mp4"
    assert main(["record", "serve", "--policy", "random", "--out", str(gif), "--scale", "2"]) == 0
    assert main(["record", "serve", "--policy", "random", "--out", str(mp4)]) == 0
    assert gif.read_bytes()[:6] == b"GIF89a" and mp4.stat().st_size > 1000
    import imageio.v2 as imageio

    frames = imageio.mimread(gif)
    assert frames[0].shape[:2] == (300, 400) and len(frames) > 5


def test_bad_input_exits_2(capsys, tmp_path):
    assert main(["record", "serve", "--out", str(tmp_path / "x.avi"), "--policy", "random"]) == 2
    assert "must end in .gif or .mp4" in capsys.readouterr().err
    assert main(["evaluate", "serve", "--episodes", "0"]) == 2
    assert main(["evaluate", "serve", "--dynamics", "storm", "--episodes", "1"]) == 2
    assert "unknown dynamics" in capsys.readouterr().err
    try:
        main(["evaluate", "tennis"])
    except SystemExit as e:
        assert e.code == 2
    else:
        raise AssertionError("an unknown task must exit")


def test_play_runs_with_the_keyboard_policy_until_the_window_closes(monkeypatch):
    import pygame

    calls = {"n": 0}
    real_get = pygame.event.get

    def fake_get(*args, **kwargs):
        calls["n"] += 1
        real_get(*args, **kwargs)
        return [pygame.event.Event(pygame.QUIT)] if calls["n"] > 40 else []

    monkeypatch.setattr(pygame.event, "get", fake_get)

    class NoWaitClock:  # play at full speed
        def tick(self, fps=0):
            return 0

    monkeypatch.setattr(pygame.time, "Clock", NoWaitClock)
    assert main(["play", "counter"]) == 0
    assert calls["n"] == 41
    assert not pygame.display.get_init()


def test_evaluate_and_record_the_thesis_preset(capsys, tmp_path):
    args = ["evaluate", "counter", "--preset", "thesis", "--policy", "random", "--episodes", "20"]
    assert main([*args, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["episodes"] == 20 and 0 <= out["HR"] <= 100
    assert main(["evaluate", "serve", "--preset", "thesis", "--episodes", "2"]) == 2
    assert "thesis preset has none" in capsys.readouterr().err  # no heuristic there
    gif = tmp_path / "serve.gif"
    assert main(["record", "serve", "--preset", "thesis", "--policy", "random", "--out",
                 str(gif)]) == 0  # fmt: skip
    assert gif.stat().st_size > 1000
