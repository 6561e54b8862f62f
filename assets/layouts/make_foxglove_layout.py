"""Writes the Foxglove layout for gaitlab logs beside this file: gaitlab.foxglove-layout.json
(Foxglove's current format) and gaitlab.lichtblick-layout.json (the classic format that
Lichtblick and older Foxglove versions import).

usage: python assets/layouts/make_foxglove_layout.py      (needs `pip install foxglove-sdk==0.30.3`)

The layout uses only the topics of a gaitlab MCAP (docs/logging.md): a 3-D panel showing the
URDF from /robot_description posed by /tf, the ZMP points (/viz/zmp) and the support polygons;
plots of joint torque and speed, ZMP measured vs planned (x and y) with the CoM, the stability
margins and the vertical contact forces; the /events log.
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
    return plot(title, [series(f"/joint_states.{field}[{JOINTS.index(j)}]", j) for j in PLOTTED],
                y_label)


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
                "/viz/zmp": fl.BaseRendererPointCloudTopicSettings(
                    visible=True, point_size=12, color_mode="colormap", color_field="intensity",
                    color_map="turbo", min_value=0, max_value=1),
                "/support_polygon/measured": fl.BaseRendererRosPolygonTopicSettings(
                    visible=True, color="#ff5a36", line_width=0.01),
                "/support_polygon/planned": fl.BaseRendererRosPolygonTopicSettings(
                    visible=True, color="#36a2ff", line_width=0.01),
            },
        ),
    )


def layout():
    zmp = plot("ZMP measured vs planned, and CoM (m)", [
        series("/zmp/measured.point.x", "x measured"),
        series("/zmp/planned.point.x", "x planned", line_style="dashed"),
        series("/zmp/measured.point.y", "y measured"),
        series("/zmp/planned.point.y", "y planned", line_style="dashed"),
        series("/com.point.x", "CoM x", line_style="dotted"),
        series("/com.point.y", "CoM y", line_style="dotted"),
    ], "m")
    margins = plot("Stability margin (m)", [
        series("/margin/measured.margin", "measured"),
        series("/margin/planned.margin", "planned", line_style="dashed"),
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
        fl.SplitItem(content=zmp),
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
