"""Writes assets/layouts/gaitlab.rbl, the Rerun blueprint for gaitlab MCAP logs.

usage: target/mcap-venv/bin/python tools/make_rerun_blueprint.py [OUT.rbl] [--collapsed] [--at-end]
       (the venv that tools/mcap_check_venv.sh creates has the pinned rerun-sdk 0.41.0)

A blueprint applies to recordings whose application id is APPLICATION_ID, so convert a log
with `rerun mcap convert run.mcap --application-id gaitlab --timeline-type duration -o run.rrd`
(time then reads as seconds from the start, not as a 1970 date) and open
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
ZMP_COLORS = [(255, 0, 212), (0, 229, 255)]  # measured magenta, planned cyan (as in Foxglove)
ZMP_RADII = [0.04, 0.03]                      # m: the measured point drawn larger

# One colour per joint, in the 12 joints' order, the same as the Foxglove layout's
# (assets/layouts/make_foxglove_layout.py): a hue per kind, the left leg saturated, the right light.
JOINT_COLORS = [
    "#7b3fb5", "#d0641a", "#1f5fbf", "#c8102e", "#1a8c3a", "#b08d00",
    "#b48be0", "#f3a86b", "#6fa3ef", "#f07c8c", "#73cf8c", "#e6c84d",
]


# The static scene and the per-tick CoM and contact forces, as in the Foxglove layout:
# entity -> (colour, radius m).
SCENE = {
    "/viz/terrain": ("#8a7f6a", 0.006),
    "/viz/footholds": ("#ffffff", 0.006),
    "/viz/trunk_path": ("#ffd23f", 0.008),
    "/viz/com": ("#ff8c00", 0.03),
    "/viz/com_path": ("#ff8c00", 0.005),
    "/viz/contact_forces": ("#39ff14", 0.01),
}


def rgb(hex_color):
    return tuple(int(hex_color[i:i + 2], 16) for i in (1, 3, 5))


def joint_lines():
    """The 12 per-joint series of a JointState plot in the shared joint colours."""
    return rr.SeriesLines.from_fields(colors=[rgb(c) for c in JOINT_COLORS])

WRENCH = "geometry_msgs.msg.WrenchStamped:message"
POINT = "geometry_msgs.msg.PointStamped:message"
MARGIN = "gaitlab_msgs.msg.Margin:message"


def field_lines(component, series, color=None):
    """One SeriesLines visualizer per (field selector, legend name) of a reflected ROS 2
    message component: the plot shows exactly these fields, named (in `color`, if given)."""
    extra = {} if color is None else {"colors": [color]}
    return [
        rr.SeriesLines(names=name, **extra).visualizer(mappings=[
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
        name="Robot: ZMP measured magenta, planned cyan; CoM and its path orange, trunk path gold, forces green",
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
            **{e: rr.Points3D.from_fields(colors=[rgb(c)], radii=[r])
               for e, (c, r) in SCENE.items()},
            # The feet as edges only: the ZMPs and the forces under them stay in full colour.
            **{f"/huang2001_biped/visual_geometries/{foot}/visual_0":
               rr.Boxes3D.from_fields(fill_mode="majorwireframe") for foot in ("l_foot", "r_foot")},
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
    joints = {e: joint_lines() for e in (
        "/joint_states/effort", "/joint_states/position", "/joint_states/velocity",
        "/joint_states/planned/position", "/joint_states/planned/effort")}
    plots = rrb.Vertical(
        rrb.Tabs(
            rrb.TimeSeriesView(name="Joint torque (N·m)", origin="/joint_states/effort",
                               overrides=joints),
            rrb.TimeSeriesView(name="Joint angle (rad)", origin="/joint_states/position",
                               overrides=joints),
            rrb.TimeSeriesView(name="Planned joint angle (rad)",
                               origin="/joint_states/planned/position", overrides=joints),
            rrb.TimeSeriesView(name="Feed-forward torque (N·m)",
                               origin="/joint_states/planned/effort", overrides=joints),
        ),
        rrb.TimeSeriesView(name="Joint speed (rad/s)", origin="/joint_states/velocity",
                           overrides=joints),
        # x (along the walk) and y (±0.13 m) apart, so that each gets its own scale.
        rrb.Tabs(*[
            rrb.TimeSeriesView(
                name=f"ZMP and CoM, {a} (m)", origin="/",
                contents=["+ /zmp/**", "+ /com"],
                overrides={
                    "/zmp/measured": field_lines(POINT, [(f".point.{a}", "ZMP measured")],
                                                 ZMP_COLORS[0]),
                    "/zmp/planned": field_lines(POINT, [(f".point.{a}", "ZMP planned")],
                                                ZMP_COLORS[1]),
                    "/com": field_lines(POINT, [(f".point.{a}", "CoM")], (150, 150, 150)),
                },
            )
            for a in "xy"
        ]),
        rrb.TimeSeriesView(
            name="Stability margin (m)", origin="/margin",
            overrides={f"/margin/{k}": field_lines(MARGIN, [(".margin", k)], c)
                       for k, c in (("measured", ZMP_COLORS[0]), ("planned", ZMP_COLORS[1]))},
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
