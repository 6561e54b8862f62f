"""Checks the shipped Foxglove / Lichtblick layouts against a real gaitlab log.

usage: python tools/check_layouts.py RUN.mcap      (run by tools/ci_mcap_check.sh in its venv)

For both layout files of assets/layouts it checks what made plots come up empty or untitled
before (issue 15, item 8): every plot series is enabled (Lichtblick and Foxglove Studio 1.x skip
the others), every panel has a title (the classic file under both `lichtblickPanelTitle` and
`foxglovePanelTitle`), and every message path resolves, in the ROS 2 messages of the log as
decoded by the mcap-ros2 reader, to a finite number in at least one message; every topic the
3-D panel names exists in the log. Exit 0 when all hold; otherwise one line per fault.
"""
import json
import math
import re
import sys
from pathlib import Path

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory

ROOT = Path(__file__).resolve().parent.parent
LAYOUTS = ROOT / "assets" / "layouts"


def plot_panels_new(node):
    """(title, config) of every panel of the new-format layout tree."""
    if node.get("type") == "panel":
        yield node.get("panelType"), node.get("title"), node.get("config", {})
    for item in node.get("items", []):
        yield from plot_panels_new(item["content"])


def panels_classic(doc):
    for pid, cfg in doc["configById"].items():
        yield pid.split("!")[0], cfg


def resolve(msg, rest):
    """Follows `.field` and `[index]` steps of a message path; None if a step is missing."""
    value = msg
    for name, index in re.findall(r"\.([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]", rest):
        try:
            value = getattr(value, name) if name else value[int(index)]
        except (AttributeError, IndexError, TypeError):
            return None
    return value


def main():
    if len(sys.argv) != 2:
        print(__doc__)
        return 2
    log = sys.argv[1]
    series = []  # (layout file, panel title, path)
    three_d_topics = []
    faults = []

    new_file = LAYOUTS / "gaitlab.foxglove-layout.json"
    for kind, title, cfg in plot_panels_new(json.loads(new_file.read_text())["content"]):
        if not title:
            faults.append(f"{new_file.name}: a {kind} panel has no title")
        for p in cfg.get("paths", []):
            if p.get("enabled") is not True:
                faults.append(f"{new_file.name}: {title}: series {p.get('value')} not enabled")
            series.append((new_file.name, title, p["value"]))
        three_d_topics += [(new_file.name, t) for t in cfg.get("topics", {})]
        three_d_topics += [(new_file.name, layer["topic"]) for layer in
                           cfg.get("layers", {}).values() if "topic" in layer]

    classic_file = LAYOUTS / "gaitlab.lichtblick-layout.json"
    for kind, cfg in panels_classic(json.loads(classic_file.read_text())):
        title = cfg.get("lichtblickPanelTitle")
        if not title or cfg.get("foxglovePanelTitle") != title:
            faults.append(f"{classic_file.name}: a {kind} panel lacks lichtblickPanelTitle "
                          f"and foxglovePanelTitle")
        for p in cfg.get("paths", []):
            if p.get("enabled") is not True:
                faults.append(f"{classic_file.name}: {title}: series {p.get('value')} not enabled")
            series.append((classic_file.name, title, p["value"]))
        three_d_topics += [(classic_file.name, t) for t in cfg.get("topics", {})]

    with open(log, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = {c.topic for c in reader.get_summary().channels.values()}
        # Longest topic first: a path starts with its topic, whose name may hold dots never.
        def split(path):
            for t in sorted(topics, key=len, reverse=True):
                if path.startswith(t + ".") or path.startswith(t + "["):
                    return t, path[len(t):]
            return None, None
        wanted = {}
        for file, title, path in series:
            topic, rest = split(path)
            if topic is None:
                faults.append(f"{file}: {title}: {path}: no such topic in {log}")
            else:
                wanted.setdefault(topic, set()).add(rest)
        found = {(t, r): False for t, rs in wanted.items() for r in rs}
        for _schema, channel, _message, msg in reader.iter_decoded_messages(
                topics=list(wanted)):
            for rest in wanted[channel.topic]:
                v = resolve(msg, rest)
                if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v):
                    found[(channel.topic, rest)] = True
    for (topic, rest), ok in sorted(found.items()):
        if not ok:
            faults.append(f"{topic}{rest}: resolves to no finite number in any message of {log}")
    for file, t in three_d_topics:
        if t not in topics:
            faults.append(f"{file}: 3-D panel topic {t} is not in {log}")

    for line in faults:
        print(f"FAIL {line}")
    n = len({p for _, _, p in series})
    print(f"layouts: {len(series)} plot series ({n} distinct paths), {len(three_d_topics)} 3-D "
          f"topics checked against {log}: {'PASS' if not faults else 'FAIL'}")
    return 1 if faults else 0


if __name__ == "__main__":
    sys.exit(main())
