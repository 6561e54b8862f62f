"""Writes the Foxglove layout for gaitlab logs beside this file: gaitlab.foxglove-layout.json
(Foxglove's current format) and gaitlab.lichtblick-layout.json (the classic format that
Lichtblick and older Foxglove versions import).

usage: python assets/layouts/make_foxglove_layout.py      (needs `pip install foxglove-sdk==0.30.3`)

The layout uses only the topics of a gaitlab MCAP (docs/logging.md): a 3-D panel showing the
URDF from /robot_description posed by /tf, the ZMP points (/viz/zmp), the support polygons,
the ground, the planned footholds and trunk path, the CoM and the contact-force arrows;
plots of joint torque and speed (one colour per joint, as in the Rerun blueprint), ZMP measured
vs planned with the CoM (x and y apart), the stability margins and the vertical contact forces;
the /events log.
"""
import copy
from pathlib import Path

import foxglove.layouts as fl

JOINTS = [
    "l_hip_yaw", "l_hip_roll", "l_hip_pitch", "l_knee", "l_ankle_pitch", "l_ankle_roll",
    "r_hip_yaw", "r_hip_roll", "r_hip_pitch", "r_knee", "r_ankle_pitch", "r_ankle_roll",
]
# Joints worth a default plot (the sagittal ones); the others are one click away in the panel.
PLOTTED = ["l_hip_pitch", "l_knee", "l_ankle_pitch", "r_hip_pitch", "r_knee", "r_ankle_pitch"]
# One colour per joint, the same in every plot and in the Rerun blueprint
# (tools/make_rerun_blueprint.py): a hue per joint kind, the left leg saturated, the right light.
JOINT_COLORS = {
    "l_hip_yaw": "#7b3fb5", "l_hip_roll": "#d0641a", "l_hip_pitch": "#1f5fbf",
    "l_knee": "#c8102e", "l_ankle_pitch": "#1a8c3a", "l_ankle_roll": "#b08d00",
    "r_hip_yaw": "#b48be0", "r_hip_roll": "#f3a86b", "r_hip_pitch": "#6fa3ef",
    "r_knee": "#f07c8c", "r_ankle_pitch": "#73cf8c", "r_ankle_roll": "#e6c84d",
}
# The ZMPs and support polygons in bright colours unlike the robot's: measured magenta,
# planned cyan (the same in the Rerun blueprint).
MEASURED, PLANNED = "#ff00d4", "#00e5ff"
# The static scene and the per-tick CoM and contact forces (point clouds, so that both viewers
# draw them; the same colours in the Rerun blueprint): topic -> (colour, point size px).
SCENE = {
    "/viz/terrain": ("#8a7f6a", 3),
    "/viz/footholds": ("#ffffff", 4),
    "/viz/trunk_path": ("#ffd23f", 4),
    "/viz/com": ("#ff8c00", 14),
    "/viz/com_path": ("#ff8c00", 3),
    "/viz/contact_forces": ("#39ff14", 6),
}


def series(value, label, **kw):
    # `enabled` must be set: Lichtblick and Foxglove Studio 1.x draw only enabled series.
    return fl.PlotSeries(value=value, label=label, enabled=True, timestamp_method="receiveTime",
                         **kw)


def plot(title, paths, y_label):
    return fl.PlotPanel(
        title=title,
        config=fl.PlotConfig(paths=paths, y_axis_label=y_label, show_legend=True,
                             legend_display="floating", is_synced=True),
    )


def joint_plot(title, field, y_label):
    return plot(title, [series(f"/joint_states.{field}[{JOINTS.index(j)}]", j,
                               color=JOINT_COLORS[j]) for j in PLOTTED], y_label)


def three_d():
    return fl.ThreeDeePanel(
        title="Robot",
        config=fl.ThreeDeeConfig(
            follow_tf="trunk",
            follow_mode="follow-position",
            fixed_frame="world",
            camera_state=fl.ThreeDeeCameraState(distance=3.0, phi=65.0, theta_offset=60.0,
                                                perspective=True),
            layers={
                "grid": fl.BaseRendererGridLayerSettings(instance_id="grid", label="Ground",
                                                         frame_id="world", size=10,
                                                         divisions=50),
                "urdf": fl.BaseRendererUrdfLayerSettings(instance_id="urdf", label="Biped (URDF)",
                                                         source_type="topic",
                                                         topic="/robot_description",
                                                         display_mode="visual"),
            },
            topics={
                # intensity 0 (measured) → magenta, 1 (planned) → cyan.
                "/viz/zmp": fl.BaseRendererPointCloudTopicSettings(
                    visible=True, point_size=20, color_mode="gradient", color_field="intensity",
                    gradient=[MEASURED, PLANNED], min_value=0, max_value=1),
                "/support_polygon/measured": fl.BaseRendererRosPolygonTopicSettings(
                    visible=True, color=MEASURED, line_width=0.01),
                "/support_polygon/planned": fl.BaseRendererRosPolygonTopicSettings(
                    visible=True, color=PLANNED, line_width=0.01),
                **{t: fl.BaseRendererPointCloudTopicSettings(
                    visible=True, point_size=size, color_mode="flat", flat_color=color)
                   for t, (color, size) in SCENE.items()},
            },
        ),
    )


def layout():
    # x (along the walk, 0 to 4.6 m) and y (±0.13 m) apart, so that each gets its own scale.
    zmp_x = plot("ZMP and CoM, x (m)", [
        series("/zmp/measured.point.x", "ZMP measured", color=MEASURED),
        series("/zmp/planned.point.x", "ZMP planned", color=PLANNED, line_style="dashed"),
        series("/com.point.x", "CoM", color="#888888", line_style="dotted"),
    ], "m")
    zmp_y = plot("ZMP and CoM, y (m)", [
        series("/zmp/measured.point.y", "ZMP measured", color=MEASURED),
        series("/zmp/planned.point.y", "ZMP planned", color=PLANNED, line_style="dashed"),
        series("/com.point.y", "CoM", color="#888888", line_style="dotted"),
    ], "m")
    margins = plot("Stability margin (m)", [
        series("/margin/measured.margin", "measured", color=MEASURED),
        series("/margin/planned.margin", "planned", color=PLANNED, line_style="dashed"),
    ], "m")
    contact = plot("Contact force z (N)", [
        series("/contact/l_foot.wrench.force.z", "left foot"),
        series("/contact/r_foot.wrench.force.z", "right foot"),
    ], "N")
    events = fl.LogPanel(title="Events", config=fl.LogConfig(topic_to_render="/events",
                                                              show_name=True, show_level=True))
    left = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(proportion=3, content=three_d()),
        fl.SplitItem(proportion=1, content=events),
    ])
    right = fl.SplitContainer(direction="column", items=[
        fl.SplitItem(content=joint_plot("Joint torque (N·m)", "effort", "N·m")),
        fl.SplitItem(content=joint_plot("Joint speed (rad/s)", "velocity", "rad/s")),
        fl.SplitItem(content=zmp_x),
        fl.SplitItem(content=zmp_y),
        fl.SplitItem(content=margins),
        fl.SplitItem(content=contact),
    ])
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=left),
        fl.SplitItem(proportion=2, content=right),
    ]))


# Classic layout format (Lichtblick, older Foxglove): panels in `configById` under ids
# "<PanelType>!<name>", arranged by a binary mosaic tree. Panel types differ from the new format.
CLASSIC_TYPE = {"ThreeDee": "3D", "Plot": "Plot", "Log": "RosOut"}


def to_classic(new):
    """The same layout in the classic `configById` + `layout` format."""
    config_by_id = {}
    counter = {}

    def panel(p):
        kind = CLASSIC_TYPE[p["panelType"]]
        counter[kind] = counter.get(kind, 0) + 1
        pid = f"{kind}!gaitlab{counter[kind]}"
        cfg = copy.deepcopy(p.get("config", {}))
        if kind == "3D":
            # Lichtblick builds the URDF from a visible /robot_description topic; its custom
            # URDF layer is left out so the robot is not drawn twice.
            cfg["layers"] = {k: v for k, v in cfg.get("layers", {}).items()
                             if v.get("layerId") != "foxglove.Urdf"}
            cfg.setdefault("topics", {})["/robot_description"] = {"visible": True}
        if "title" in p:
            # Lichtblick >= 1.15 reads its own key; older Lichtblick and Foxglove 1.x the other.
            cfg["lichtblickPanelTitle"] = p["title"]
            cfg["foxglovePanelTitle"] = p["title"]
        config_by_id[pid] = cfg
        return pid

    def tree(node):
        if node.get("type") == "panel":
            return panel(node)
        items = node["items"]
        direction = node["direction"]
        # fold the n-ary split into nested binary splits with the same proportions
        def fold(its):
            if len(its) == 1:
                return tree(its[0]["content"])
            first, rest = its[0], its[1:]
            total = sum(x.get("proportion", 1) for x in its)
            return {"direction": direction, "first": tree(first["content"]), "second": fold(rest),
                    "splitPercentage": round(100 * first.get("proportion", 1) / total, 2)}
        return fold(items)

    mosaic = tree(new["content"])
    return {"configById": config_by_id, "globalVariables": {}, "userNodes": {},
            "playbackConfig": {"speed": 1}, "layout": mosaic}


def main():
    import json
    here = Path(__file__).resolve().parent
    new = json.loads(layout().to_json())
    for name, doc in [("gaitlab.foxglove-layout.json", new),
                      ("gaitlab.lichtblick-layout.json", to_classic(new))]:
        text = json.dumps(doc, indent=2) + "\n"
        (here / name).write_text(text)
        print(f"wrote {here / name} ({len(text)} bytes)")


if __name__ == "__main__":
    main()
