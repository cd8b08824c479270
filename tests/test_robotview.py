"""The dashboard's robot view: the scene drawn in another process from copies of its state,
shown as half-block cells."""

import time

import numpy as np

from gesturefsm import shipped
from gesturefsm.robot.scene import load_scene
from gesturefsm.robot.sim import Simulation
from gesturefsm.ui.panels import latest_lines
from gesturefsm.robot.mirror import apply_state, downsample, read_state
from gesturefsm.ui.robotview import RobotView, half_blocks


def test_each_cell_is_an_upper_and_a_lower_pixel():
    image = np.array(
        [[[255, 0, 0], [0, 0, 255]], [[0, 255, 0], [255, 255, 255]]], dtype=np.uint8
    )  # 2 px tall, 2 wide: one row of cells
    text = half_blocks(image)
    assert text.plain == "▀▀"
    (s0, e0, st0), (s1, e1, st1) = [(sp.start, sp.end, sp.style) for sp in text.spans]
    assert (st0.color.triplet, st0.bgcolor.triplet) == ((255, 0, 0), (0, 255, 0))
    assert (st1.color.triplet, st1.bgcolor.triplet) == ((0, 0, 255), (255, 255, 255))


def test_a_picture_is_the_mean_of_its_supersampled_pixels():
    image = np.zeros((4, 4, 3), np.uint8)
    image[:2, :2] = 200  # the top-left block: 4 pixels of 200
    image[0, 2] = 100  # one of the top-right block's 4
    out = downsample(image, 2)
    assert out.shape == (2, 2, 3) and out[0, 0, 0] == 200 and out[0, 1, 0] == 25 and out[1, 1, 0] == 0


def test_the_mirror_takes_the_arm_and_the_objects_where_the_scene_has_them():
    scene = load_scene(shipped.path("scenes/all_tasks.yaml"))
    with Simulation(scene) as sim, Simulation(scene) as mirror:
        q = np.array([0.3, 0.5, -0.2, -1.2, 0.1, 0.9, 0.4])
        sim.reset(q=q)
        sim.p.resetBasePositionAndOrientation(
            sim.bodies["box_a"], (0.5, 0.1, 0.2), (0, 0, 0, 1), physicsClientId=sim.cid
        )
        apply_state(mirror, read_state(sim, 1.5))
        assert np.allclose(mirror.q(), q)
        assert np.allclose(mirror.box_position("box_a"), (0.5, 0.1, 0.2))


def _until(condition, timeout_s=120.0):
    for _ in range(int(timeout_s / 0.05)):
        if condition():
            return True
        time.sleep(0.05)
    return condition()


def test_the_view_draws_the_state_it_was_given_in_a_process_of_its_own():
    """A moved arm is a different picture; the picture has the panel's size in cells."""
    scene = load_scene(shipped.path("scenes/all_tasks.yaml"))

    class Tick:
        def __init__(self, t):
            self.t = t

    with Simulation(scene) as sim:
        view = RobotView(sim.renderer(), hz=4.0, size=(30, 10)).start()
        try:
            view.observe(Tick(0.0))
            assert _until(view.caught_up), "no picture from the renderer"
            assert view.image.shape == (20, 30, 3) and view.image_t == 0.0 and view.poll()
            home = view.image.copy()
            view.observe(Tick(0.1))  # sooner than 1 / hz: not copied
            assert view.caught_up() and view.image_t == 0.0
            sim.reset(q=np.array([1.2, 0.8, 0.0, -0.6, 0.0, 0.5, 0.0]))
            view.observe(Tick(0.25))
            assert _until(lambda: view.image_t == 0.25)
            assert np.abs(view.image.astype(int) - home).sum() > 1000  # the arm moved in the picture
            view.resize(20, 6)  # the panel shrank: drawn again
            assert _until(view.caught_up) and view.image.shape == (12, 20, 3)
            assert view._proc.pid != __import__("os").getpid()
        finally:
            view.close()
        assert view._proc.poll() is not None  # the renderer ended with the view


def test_the_event_log_shows_the_newest_lines_that_fit():
    lines = [f"{t:7.2f} right hold   grab" for t in range(8)] + [f"{8:7.2f} robot " + "x" * 40]
    # 25 columns, 4 rows: the long newest line wraps to 3 rows, one older line fits above it
    assert latest_lines(lines, 25, 4) == ["7.00 right hold   grab", "8.00 robot " + "x" * 40]
    assert latest_lines(lines[:3], 40, 10) == [
        "0.00 right hold   grab",
        "1.00 right hold   grab",
        "2.00 right hold   grab",
    ]
    assert latest_lines(["   9.00 a", "  10.00 b"], 40, 2) == [" 9.00 a", "10.00 b"]  # times stay aligned
