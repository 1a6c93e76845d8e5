"""Pictures that never mislead: the final frame, the α rule, the last command, open-loop runs, names."""

from __future__ import annotations


import numpy as np
import pytest

from sandbox.cli import ascii_name, main
from sandbox.render._panel import readout_values
from sandbox.sim import Simulation
from sandbox.trajectory import Trajectory
from sandbox.world import load_world


def _still(world, n: int, dt: float, outcome: str, pose=(0.5, 0.5, 0.0)) -> Trajectory:
    """n rows of a robot standing at ``pose``, driving to the goal, with ``outcome`` recorded."""
    z2, z3 = np.zeros((n, 2)), np.zeros((n, 3))
    return Trajectory(t=np.arange(n) * dt, pose=np.tile(pose, (n, 1)), requested=z2, applied=z2.copy(),
                      saturated=z2.astype(bool), encoders=z2.astype(np.int64), slip=z2.astype(bool),
                      bumped=np.zeros(n, bool), target=np.tile(tuple(world.goal), (n, 1)), estimate=z3 + np.nan,
                      meta={"robot": world.robot.name, "outcome": outcome})


def test_the_final_video_frame_is_the_last_row_and_names_the_outcome():
    from sandbox.render import FrameRenderer
    from sandbox.render.video import frame_times

    world = load_world("empty")
    run = _still(world, 535, 0.05, "timeout")
    assert run.t[-1] == 534 * 0.05 and 801 / 30 < run.t[-1]  # 26.7 < 26.700000000000003
    times = frame_times(run, fps=30)
    assert times[-1] == run.t[-1]
    renderer = FrameRenderer(world, run, size=(480, 360))
    assert renderer._time_row(float(times[-1]))[1] == len(run) - 1
    assert np.array_equal(renderer.frame(float(times[-1])), renderer.frame(len(run) - 1))
    values = readout_values(run, len(run) - 1, float(times[-1]), run.pose[-1], world.goal, np.zeros((0, 3)),
                            0, run.t[-1])
    assert values["status"][0] == "timeout"


def test_alpha_is_left_out_once_the_position_is_reached():
    from sandbox.render.summary import summary_figure

    world = load_world("empty")
    goal = world.goal
    tol = world.settings.position_tolerance
    near = _still(world, 10, 0.05, "reached", pose=(goal.x + 0.5 * tol, goal.y, goal.theta + 0.3))
    far = _still(world, 10, 0.05, "timeout", pose=(goal.x - 0.3, goal.y - 0.2, 0.0))
    args = (np.zeros((0, 3)), 0, 0.45, tol)
    assert readout_values(near, 9, 0.45, near.pose[9], goal, *args)["alpha"][0].strip() == "—"
    assert readout_values(far, 9, 0.45, far.pose[9], goal, *args)["alpha"][0].strip() != "—"
    subtitle = lambda tr: " ".join(t.get_text() for t in summary_figure(world, tr).texts)  # noqa: E731
    assert "α =" not in subtitle(near) and "η =" in subtitle(near)
    assert "α =" in subtitle(far)


def test_the_last_row_shows_the_command_that_brought_the_robot_there():
    world = load_world("empty")
    sim = Simulation(world)
    sim.reset(0)
    sim.step((4.0, 2.0))
    live = sim.trajectory()  # what env.render() draws: the state now, no command of its own yet
    assert live.requested[-1].tolist() == [0.0, 0.0]
    values = readout_values(live, len(live) - 1, live.t[-1], live.pose[-1], world.goal, np.zeros((0, 3)), 0,
                            live.t[-1])
    assert (values["reqL"][0].strip(), values["reqR"][0].strip()) == ("+4.00", "+2.00")


def test_an_open_loop_summary_names_no_goal_and_plots_no_error_terms():
    from sandbox.controllers.openloop import run_open_loop
    from sandbox.render.summary import summary_figure

    world = load_world("empty")
    figure = summary_figure(world, run_open_loop(world, [(3.0, 3.0, 1.0), (-2.0, 2.0, 0.5)]))
    title = figure._suptitle.get_text()
    assert "open loop (no goal)" in title and "no outcome recorded" not in title
    labels = [ax.get_ylabel() for ax in figure.axes]
    assert not any(label.startswith(("ρ", "α", "η")) for label in labels)
    assert "heading θ [rad]" in labels


def test_the_readout_panel_is_there_at_notebook_size_and_the_title_is_whole():
    from sandbox.render import FrameRenderer

    world = load_world("doorway").fitted_to("turtlebot3-burger")
    run = _still(world, 5, 0.05, "reached", pose=tuple(world.start))
    small = FrameRenderer(world, run, size=(320, 240))
    assert small.layout.panel != "none"
    assert FrameRenderer(world, run, size=(240, 180)).layout.panel == "none"
    texts = [t.get_text() for t in FrameRenderer(world, run, size=(800, 600)).figure.texts]
    assert world.name in texts and "turtlebot3-burger" in texts


@pytest.mark.parametrize("text, name", [("doorway×3", "doorway-x3"), ("maze", "maze"),
                                        ("Ünïcode sölution", "Unicode-solution"), ("×", "x"), ("", "run")])
def test_generated_file_names_are_ascii(text, name):
    assert ascii_name(text) == name


def test_commands_write_ascii_file_names(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["plan", "doorway", "--robot", "turtlebot3-burger"]) == 0
    written = [p.name for p in (tmp_path / "renders").iterdir()]
    assert written and all(name.isascii() for name in written), written
    assert "plan-doorway-x3-RRTConnect.png" in written
