"""Writes assets/layouts/gaitlab.rbl, the Rerun blueprint for gaitlab MCAP logs.

usage: target/mcap-venv/bin/python tools/make_rerun_blueprint.py [OUT.rbl]
       (the venv that tools/mcap_check_venv.sh creates has the pinned rerun-sdk 0.41.0)

A blueprint applies to recordings whose application id is APPLICATION_ID, so convert a log
with `rerun mcap convert run.mcap --application-id gaitlab -o run.rrd` and open
`rerun run.rrd assets/layouts/gaitlab.rbl`. Entity paths are the MCAP topic names; Rerun 0.41
turns sensor_msgs/JointState into per-joint scalar series (/joint_states/{position,velocity,
effort}) and plots the fields of the other ROS 2 messages (PointStamped, WrenchStamped,
gaitlab_msgs/Margin) as scalars in a time-series view.
"""
import sys
from pathlib import Path

import rerun.blueprint as rrb

APPLICATION_ID = "gaitlab"


def blueprint() -> rrb.Blueprint:
    robot = rrb.Spatial3DView(
        name="Robot (URDF + /tf, ZMP points)",
        origin="/",
        contents=[
            "+ /**",
            "- /huang2001_biped/collision_geometries/**",
            "- /joint_states/**",
            "- /events/**",
            "- /robot_description/**",
        ],
    )
    plots = rrb.Vertical(
        rrb.Tabs(
            rrb.TimeSeriesView(name="Joint torque (N·m)", origin="/joint_states/effort"),
            rrb.TimeSeriesView(name="Joint angle (rad)", origin="/joint_states/position"),
            rrb.TimeSeriesView(name="Planned joint angle (rad)", origin="/joint_states/planned/position"),
        ),
        rrb.TimeSeriesView(name="Joint speed (rad/s)", origin="/joint_states/velocity"),
        rrb.TimeSeriesView(name="ZMP measured vs planned, CoM (m)", origin="/",
                           contents=["+ /zmp/**", "+ /com/**"]),
        rrb.TimeSeriesView(name="Stability margin (m)", origin="/margin"),
        rrb.TimeSeriesView(name="Contact wrench (N, N·m)", origin="/contact"),
    )
    left = rrb.Vertical(
        robot,
        rrb.TextLogView(name="Events", origin="/events"),
        row_shares=[4, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, plots, column_shares=[3, 2]),
        rrb.TimePanel(timeline="message_log_time", expanded=True),
        collapse_panels=False,
    )


def main() -> None:
    root = Path(__file__).resolve().parent.parent
    out = Path(sys.argv[1]) if len(sys.argv) > 1 else root / "assets" / "layouts" / "gaitlab.rbl"
    blueprint().save(APPLICATION_ID, str(out))
    print(f"wrote {out} ({out.stat().st_size} bytes) for application id {APPLICATION_ID!r}")


if __name__ == "__main__":
    main()
