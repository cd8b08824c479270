"""The robot: IK, its bench, and the ROS 2 tools (a simulated arm over Zenoh, an echo of a real one)."""

from __future__ import annotations

import sys


from gesturefsm.errors import ConfigError, OptionError
from gesturefsm.cli.common import EXIT_FAILED, EXIT_OK, add_arm_arg, arm_option, emit, count, command


def cmd_ik(args) -> int:
    """Solve one IK goal for an arm's tool (the iiwa's by default) in its base frame."""
    from gesturefsm.robot.armfile import load_arm
    from gesturefsm.robot.ik import IKSolver

    solver = IKSolver(load_arm(arm_option(args)))
    if args.q0 is not None and len(args.q0) != solver.dof:
        raise OptionError("q0", f"{len(args.q0)} joints given, the arm {solver.arm.name} has {solver.dof}")
    try:
        res = solver.solve(args.pos, args.quat, seed_q=args.q0)
    except ValueError as e:
        raise ConfigError(str(e), "--pos") from None
    d = res.as_dict()
    human = (
        f"{'converged' if res.converged else 'NOT converged'}: q = {', '.join(f'{v:.4f}' for v in res.q)}\n"
        f"  position error {res.pos_err_m * 1e3:.3f} mm, orientation error {res.rot_err_rad:.2e} rad, "
        f"manipulability {res.manipulability:.4f}, {res.ms:.2f} ms"
    )
    emit(args, human, d)
    return EXIT_OK if res.converged else EXIT_FAILED


def cmd_arms(args) -> int:
    """List the shipped arms: name, joints, tool, reach and where the URDF comes from; an arm whose
    extra is not installed is marked with the extra that adds it."""
    from gesturefsm.robot.armfile import load_arm, shipped_arms
    from gesturefsm.robot.armfit import arm_reach

    rows, lines = [], []
    for name in shipped_arms().names():
        shipped = shipped_arms().get(name)
        row = {"name": name, "file": str(shipped.path), "description": shipped.description, "extra": shipped.extra}
        if shipped.available:
            arm = load_arm(name)
            row |= {
                "available": True,
                "joints": list(arm.joint_names),
                "tool": arm.tool,
                "reach_m": arm_reach(arm),
                "urdf": str(arm.urdf_path),
                "source": arm.source,
            }
            lines.append(
                f"{name:8s} {arm.dof} joints  {arm.tool:8s} reach {row['reach_m']:.2f} m  {arm.source}  {shipped.description}"
            )
        else:
            row |= {"available": False}
            lines.append(
                f"{name:8s} (needs the {shipped.extra} extra: pip install 'gesturefsm[{shipped.extra}]')  {shipped.description}"
            )
        rows.append(row)
    lines.append(
        "(drive one: gesturefsm run pick_place --arm NAME; one's own: an arm file, docs/reference/arm-file.md)"
    )
    emit(args, "\n".join(lines), {"arms": rows})
    return EXIT_OK


def cmd_bench(args) -> int:
    """``gesturefsm bench ik``: IK speed and accuracy on random goals, and the plane test."""
    from gesturefsm.robot import ikbench

    if args.what != "ik":
        raise ConfigError(f"unknown bench {args.what!r} (known: ik)", "bench")
    out = ikbench.bench_ik(args.goals)
    plane = ikbench.plane_test()
    if args.plot:
        ikbench.plane_plot(plane, args.plot)
    err = [e for row in plane["pos_err_m"] for e in row]
    out["plane"] = {"cells": len(err), "under_1mm": sum(e < 1e-3 for e in err), "under_1cm": sum(e < 1e-2 for e in err)}
    lines = [
        f"{k:8s} success {v['success_rate']:.1%}  p50 {v['p50_ms']:.2f} ms  p99 {v['p99_ms']:.2f} ms  "
        f"max pos err {v['max_pos_err_m'] or float('nan'):.2e} m  max rot err {v['max_rot_err_rad'] or float('nan'):.2e} rad"
        for k, v in out.items()
        if isinstance(v, dict) and "p50_ms" in v
    ]
    emit(args, "\n".join(lines) + "\n" + ikbench.plane_text(plane), out)
    return EXIT_OK


def _ros2_config(args):
    """The ROS 2 configuration ``--config``, ``--endpoint`` and ``--arm`` say."""
    from gesturefsm.robot.armfile import load_arm
    from gesturefsm.robot.ros2.config import load_config

    arm = arm_option(args)
    return load_config(args.config, args.endpoint, load_arm(arm) if arm else None)


def cmd_sim_robot(args) -> int:
    """Our simulated arm as a ROS 2 robot over Zenoh, until Ctrl-C (or --seconds)."""
    from gesturefsm import shipped
    from gesturefsm.robot.ros2.link import require
    from gesturefsm.robot.ros2.simrobot import serve
    from gesturefsm.robot.scene import load_scene

    require()
    cfg = _ros2_config(args)
    scene = load_scene(args.scene or shipped.path("scenes/all_tasks.yaml"), cfg.arm)
    stats = serve(scene, cfg, gui=args.gui, seconds=args.seconds, say=lambda m: print(m, file=sys.stderr, flush=True))
    emit(args, "", stats)
    print(
        f"sim-robot: {stats['steps']} steps; refused {sum(stats['rejected'].values())} sample(s)"
        + "".join(f"; {k}: {v}" for k, v in stats["last_error"].items())
        + (
            f"; refused as a second controller: {', '.join(stats['second_controllers'])}"
            if stats["second_controllers"]
            else ""
        ),
        file=sys.stderr,
    )
    return EXIT_OK


def cmd_robot_echo(args) -> int:
    """Print what arrives from and is sent to a ROS 2 arm on the configured topics."""
    from gesturefsm.robot.ros2.echo import watch
    from gesturefsm.robot.ros2.link import require
    from gesturefsm.robot.scene import load_scene

    require()
    cfg = _ros2_config(args)
    scene = load_scene(args.scene, cfg.arm) if args.scene else None
    stats = watch(
        cfg,
        scene,
        args.seconds,
        say=lambda m: print(m, file=sys.stderr, flush=True),
    )
    emit(args, "", stats)
    return EXIT_OK


def register(sub) -> None:
    """Add this module's commands to the ``gesturefsm`` parser."""
    k = command(
        sub,
        "ik",
        "solve IK for a tool pose in an arm's base frame",
        "Solve inverse kinematics for a tool position (and orientation) in an arm's base frame (the iiwa's "
        "unless --arm names another), metres and an xyzw quaternion; prints the joint angles and the pose error.",
        [
            "gesturefsm ik --pos 0.5 0 0.1 --quat 1 0 0 0 --json",
            "gesturefsm ik --pos 0.4 0.2 0.3 --q0 0 0.5 0 -1.2 0 1 0",
            "gesturefsm ik --arm so101 --pos 0.25 0 0.05 --quat 1 0 0 0",
        ],
    )
    k.add_argument("--pos", type=float, nargs=3, required=True, metavar=("X", "Y", "Z"))
    k.add_argument(
        "--quat", type=float, nargs=4, metavar=("X", "Y", "Z", "W"), help="orientation (xyzw); free if absent"
    )
    k.add_argument("--q0", type=float, nargs="+", metavar="Q", help="warm-start joint angles (rad), one a joint")
    add_arm_arg(k)
    k.set_defaults(func=cmd_ik)

    a = command(
        sub,
        "arms",
        "list the shipped arms",
        "List the shipped arms: each one's name, joints, tool, reach and where its URDF comes from. Arms "
        "from an extra that is not installed are marked with the extra. --arm NAME takes one; --arm FILE an "
        "arm file of one's own.",
        ["gesturefsm arms", "gesturefsm arms --json"],
    )
    a.set_defaults(func=cmd_arms)

    b = command(
        sub,
        "bench",
        "measurements (ik)",
        "Measure the IK solver: success rate, time per solve (p50, p99) and errors over random reachable "
        "goals, and a plane of goals across the table.",
        ["gesturefsm bench ik --goals 100 --json", "gesturefsm bench ik --plot plane.png"],
    )
    b.add_argument("what", choices=["ik"], help="what to measure")
    b.add_argument("--goals", type=count(1), default=300, help="random reachable goals to solve")
    b.add_argument("--plot", help="save the plane test as a PNG")
    b.set_defaults(func=cmd_bench)

    sr = command(
        sub,
        "sim-robot",
        "a simulated arm as a ROS 2 robot over Zenoh (to test a bridge)",
        "Serve a simulated arm (the iiwa unless --arm or the configuration's arm: names another) as a "
        "ROS 2 robot over Zenoh (joint states out, commands in), to test the ros2 backend or a bridge "
        "without an arm. Needs the ros2 extra.",
        [
            "gesturefsm sim-robot --ros2 --seconds 30",
            "gesturefsm sim-robot --ros2 --config robots/lbr.yaml --endpoint tcp/127.0.0.1:7447",
            "gesturefsm sim-robot --ros2 --arm panda --scene scenes/pick_place.yaml",
        ],
    )
    sr.add_argument("--ros2", action="store_true", required=True, help="speak ROS 2 over Zenoh (the only way)")
    sr.add_argument("--scene", help="the scene to simulate (default: the shipped scenes/all_tasks.yaml)")
    sr.add_argument("--config", help="ROS 2 robot configuration (YAML); default: lbr_fri_ros2_stack's names")
    sr.add_argument("--endpoint", help="Zenoh endpoint to listen on (default: the configuration's)")
    sr.add_argument("--seconds", type=float, help="stop after this long (default: until Ctrl-C)")
    sr.add_argument("--gui", action="store_true", help="show pybullet's window")
    add_arm_arg(sr)
    sr.set_defaults(func=cmd_sim_robot)

    ec = command(
        sub,
        "robot-echo",
        "print what travels to and from a ROS 2 arm (for setting one up)",
        "Print what travels to and from a ROS 2 arm on the configured topics, to check a setup before "
        "driving it. Needs the ros2 extra.",
        ["gesturefsm robot-echo --ros2 --config robots/lbr.yaml --seconds 5"],
    )
    ec.add_argument("--ros2", action="store_true", required=True, help="listen over Zenoh (the only way)")
    ec.add_argument("--config", help="ROS 2 robot configuration (YAML)")
    ec.add_argument("--endpoint", help="Zenoh endpoint to connect to (default: the configuration's)")
    ec.add_argument("--scene", help="also show this scene's object poses")
    ec.add_argument("--seconds", type=float, default=10.0)
    add_arm_arg(ec)
    ec.set_defaults(func=cmd_robot_echo)
