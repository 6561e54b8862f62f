"""Writes assets/layouts/gaitlab.rbl, the Rerun blueprint for gaitlab MCAP logs.

usage: target/mcap-venv/bin/python tools/make_rerun_blueprint.py [OUT.rbl] [--collapsed] [--at-end]
       (the venv that tools/mcap_check_venv.sh creates has the pinned rerun-sdk 0.41.0)

A blueprint applies to recordings whose application id is APPLICATION_ID, so convert a log
with `rerun mcap convert run.mcap --application-id gaitlab -o run.rrd` and open
`rerun run.rrd assets/layouts/gaitlab.rbl`. Entity paths are the MCAP topic names; Rerun 0.41
turns sensor_msgs/JointState into per-joint scalar series (/joint_states/{position,velocity,
effort}) and plots the fields of the other ROS 2 messages (PointStamped, WrenchStamped,
gaitlab_msgs/Margin) as scalars in a time-series view.
"""
from pathlib import Path

import rerun as rr
import rerun.blueprint as rrb
from rerun.blueprint.encodings import VisualizerComponentMapping

APPLICATION_ID = "gaitlab"

# The two points of /viz/zmp come in a fixed order (measured, planned; docs/logging.md): the
# 3-D view styles them by index so they can be told apart.
ZMP_COLORS = [(255, 90, 54), (54, 162, 255)]  # measured orange, planned blue (as in Foxglove)
ZMP_RADII = [0.025, 0.015]                    # m: the measured point drawn larger

WRENCH = "geometry_msgs.msg.WrenchStamped:message"
POINT = "geometry_msgs.msg.PointStamped:message"
MARGIN = "gaitlab_msgs.msg.Margin:message"


def field_lines(component, series):
    """One SeriesLines visualizer per (field selector, legend name) of a reflected ROS 2
    message component: the plot shows exactly these fields, named."""
    return [
        rr.SeriesLines(names=name).visualizer(mappings=[
            VisualizerComponentMapping(target="Scalars:scalars", source_kind="SourceComponent",
                                       source_component=component, selector=selector),
        ])
        for selector, name in series
    ]


def wrench(side):
    return field_lines(WRENCH, [(f".wrench.{q}.{a}", f"{side} {q} {a}")
                                for q in ("force", "torque") for a in "xyz"])


def blueprint(collapse_panels: bool = False, at_end: bool = False) -> rrb.Blueprint:
    robot = rrb.Spatial3DView(
        name="Robot (URDF + /tf; ZMP measured orange, planned blue)",
        origin="/",
        contents=[
            "+ /**",
            "- /huang2001_biped/collision_geometries/**",
            "- /joint_states/**",
            "- /events/**",
            "- /robot_description/**",
        ],
        overrides={
            "/viz/zmp": rr.Points3D.from_fields(colors=ZMP_COLORS, radii=ZMP_RADII),
        },
        # From the side, a little ahead and above: the whole 1.2 m robot and its first steps.
        eye_controls=rrb.EyeControls3D(
            position=(1.3, -2.1, 1.1),
            look_target=(0.5, 0.0, 0.5),
            eye_up=(0.0, 0.0, 1.0),
            tracking_entity="/huang2001_biped/visual_geometries/trunk/visual_0",
        ),
    )
    contact = rrb.Tabs(
        rrb.TimeSeriesView(name="Left foot wrench (N, N·m)", origin="/contact/l_foot",
                           overrides={"/contact/l_foot": wrench("left")}),
        rrb.TimeSeriesView(name="Right foot wrench (N, N·m)", origin="/contact/r_foot",
                           overrides={"/contact/r_foot": wrench("right")}),
    )
    plots = rrb.Vertical(
        rrb.Tabs(
            rrb.TimeSeriesView(name="Joint torque (N·m)", origin="/joint_states/effort"),
            rrb.TimeSeriesView(name="Joint angle (rad)", origin="/joint_states/position"),
            rrb.TimeSeriesView(name="Planned joint angle (rad)", origin="/joint_states/planned/position"),
        ),
        rrb.TimeSeriesView(name="Joint speed (rad/s)", origin="/joint_states/velocity"),
        rrb.TimeSeriesView(
            name="ZMP measured vs planned, CoM (m)", origin="/",
            contents=["+ /zmp/**", "+ /com"],
            overrides={
                "/zmp/measured": field_lines(POINT, [(".point.x", "ZMP x measured"),
                                                     (".point.y", "ZMP y measured")]),
                "/zmp/planned": field_lines(POINT, [(".point.x", "ZMP x planned"),
                                                    (".point.y", "ZMP y planned")]),
                "/com": field_lines(POINT, [(".point.x", "CoM x"), (".point.y", "CoM y")]),
            },
        ),
        rrb.TimeSeriesView(
            name="Stability margin (m)", origin="/margin",
            overrides={f"/margin/{k}": field_lines(MARGIN, [(".margin", k)])
                       for k in ("measured", "planned")},
        ),
        contact,
    )
    left = rrb.Vertical(
        robot,
        rrb.TextLogView(name="Events", origin="/events"),
        row_shares=[4, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, plots, column_shares=[3, 2]),
        rrb.TimePanel(timeline="message_log_time",
                      state="collapsed" if collapse_panels else "expanded",
                      play_state="following" if at_end else None),
        collapse_panels=collapse_panels,
    )


def main() -> None:
    import argparse
    root = Path(__file__).resolve().parent.parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=root / "assets" / "layouts" / "gaitlab.rbl",
                    type=Path)
    ap.add_argument("--collapsed", action="store_true",
                    help="side panels folded away (for screenshots)")
    ap.add_argument("--at-end", action="store_true",
                    help="open at the end of the recording instead of its start")
    a = ap.parse_args()
    blueprint(collapse_panels=a.collapsed, at_end=a.at_end).save(APPLICATION_ID, str(a.out))
    print(f"wrote {a.out} ({a.out.stat().st_size} bytes) for application id {APPLICATION_ID!r}")


if __name__ == "__main__":
    main()
