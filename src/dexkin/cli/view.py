"""``dexkin view SCENARIO|TRAJ.npz [--port P] [--host H] [--move-object] [--cones]``: the viewer.

A scenario is built (:func:`dexkin.app.build_scenario`) and served with
:func:`dexkin.viz.viewer.view` (joint and η sliders; the friction cones shown at first with
``--cones``); a trajectory or plan file (``.npz``, written by ``dexkin simulate`` /
``dexkin plan``) is served with :func:`dexkin.viz.viewer.view_trajectory`
(a time slider), its grasp rebuilt from the scenario it records
(:func:`dexkin.app.render.trajectory_grasp`, or ``--scenario FILE``) and a plan's goal ghosted
(:func:`dexkin.app.render.plan_goal_pose`); a phased plan (``dexkin plan --modes
rolling,gaiting``) with :func:`dexkin.viz.phased.view_phased_plan` (the time slider over the
whole plan, the panel naming the phase).  Needs the viewer extra (viser); runs until Ctrl-C
or SIGTERM.  Bad input is reported as by every command (one ``error:`` line, status 2), before
the server starts.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated, Any

import typer

from dexkin.cli._common import TracebackOption, _echo, _guarded, _load

__all__ = ["view_command"]


#: File suffixes served as trajectories / plans (anything else is read as a scenario).
TRAJECTORY_SUFFIXES = (".npz",)


def view_command(
    scenario: Annotated[str, typer.Argument(
        help="The scenario file (YAML; docs/scenarios.md), or a trajectory / plan file "
             "(.npz, from dexkin simulate / dexkin plan).")],
    port: Annotated[int, typer.Option("--port", min=0, max=65535,
                                      help="The TCP port (0: any free one).")] = 8080,
    host: Annotated[str, typer.Option("--host", help="The interface to serve on "
                                                     "(0.0.0.0: every one).")] = "127.0.0.1",
    move_object: Annotated[bool, typer.Option(
        "--move-object", help="Joint sliders move the object too (default: it is held and "
                              "the contacts roll over it; scenarios only).")] = False,
    cones: Annotated[bool, typer.Option(
        "--cones", help="Show the friction cones at first (a toggle in the page; scenarios "
                        "only).")] = False,
    scenario_file: Annotated[str | None, typer.Option(
        "--scenario", metavar="FILE", help="A trajectory / plan file's scenario, when it "
                                           "records none (default: the one it records).")
    ] = None,
    traceback: TracebackOption = False,
) -> None:
    """Serve a scenario's grasp, or a trajectory or plan, in the browser (docs/viewer.md).

    Bodies, links, contact frames and the palm. A scenario: joint and contact-coordinate
    sliders that re-solve closure, friction cones, twist arrows and a panel with the analysis
    numbers. A trajectory or plan (.npz): a time slider
    and play button over its samples, t, the closure residual and the events so far, a plan's
    goal ghosted. Runs until Ctrl-C. Needs the viewer extra (pip install 'dexkin[viewer]').
    """
    viewer: Any
    with _guarded(traceback, scenario):
        if Path(scenario).suffix.lower() in TRAJECTORY_SUFFIXES:
            if move_object:
                from dexkin.exceptions import ArgumentError

                raise ArgumentError("--move-object is for a scenario's joint sliders; a "
                                    "trajectory file has a time slider")
            if cones:
                from dexkin.exceptions import ArgumentError

                raise ArgumentError("--cones is for a scenario's viewer; a trajectory file "
                                    "has a time slider")
            viewer = _trajectory_viewer(scenario, port, host, scenario_file)
            what = (f"{len(viewer.trajectory)} samples, time slider"
                    + (f", {len(viewer.plan.phases)} phases" if hasattr(viewer, "plan")
                       else "")
                    + (", goal ghost" if viewer.goal_pose is not None else ""))
        else:
            if scenario_file is not None:
                from dexkin.exceptions import ArgumentError

                raise ArgumentError("--scenario is for a trajectory or plan file (.npz); "
                                    f"{scenario} is a scenario")
            from dexkin.app import build_scenario
            from dexkin.viz.viewer import view

            built = build_scenario(_load(scenario, traceback))
            viewer = view(built, port=port, host=host, hold_object=not move_object,
                          cones=cones)
            what = f"{len(viewer.sliders)} joint sliders"
    server = viewer.server
    _echo(f"viewing {scenario} on http://{server.get_host()}:{server.get_port()} "
          f"({what}); Ctrl-C stops")
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        viewer.close()


def _trajectory_viewer(path: str, port: int, host: str, scenario: str | None = None) -> Any:
    """The viewer of a trajectory / plan file, its grasp rebuilt from the scenario it records."""
    from dexkin.app.render import (
        SCENARIO_KEY,
        phased_plan_grasp,
        plan_goal_pose,
        scenario_grasp,
        trajectory_grasp,
    )
    from dexkin.exceptions import ArgumentError
    from dexkin.trajectory import Trajectory
    from dexkin.viz.phased import is_phased_plan_file
    from dexkin.viz.viewer import view_trajectory

    if is_phased_plan_file(path):
        from dexkin.planning.phases import PhasedPlan
        from dexkin.viz.phased import view_phased_plan

        plan = PhasedPlan.load(path)
        return view_phased_plan(plan, phased_plan_grasp(plan, path, scenario), port=port,
                                host=host)
    tr = Trajectory.load(path)
    grasp = trajectory_grasp(tr, None if scenario is None else scenario_grasp(scenario))
    if grasp is None:
        raise ArgumentError(f"{path} records no scenario (metadata {SCENARIO_KEY!r}); the "
                            "viewer needs the grasp's surfaces")
    return view_trajectory(tr, grasp, goal_pose=plan_goal_pose(tr), port=port, host=host)
