"""Recover the messages of an MCAP log whose writer was killed (SIGKILL, power loss).

gaitlab writes a log as `.<name>.<pid>.<n>.partial` and renames it when it is complete, so a
killed run leaves that file: its complete chunks are readable in order, its index and summary
are missing. This script reads it sequentially up to the cut and writes every message it got,
with their schemas and channels, into a new, complete MCAP file.

usage: target/mcap-venv/bin/python tools/mcap_recover.py PARTIAL OUT.mcap
(the venv comes from `bash tools/mcap_check_venv.sh FILE`; it needs the `mcap` package only)
"""

import sys

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer


def main(src: str, dst: str) -> int:
    schemas, channels, written = {}, {}, 0
    with open(src, "rb") as f, open(dst, "wb") as out:
        w = Writer(out, compression=CompressionType.LZ4)
        w.start(profile="ros2", library="gaitlab mcap_recover")
        try:
            for rec in StreamReader(f, skip_magic=False).records:
                if isinstance(rec, Schema) and rec.id not in schemas:
                    schemas[rec.id] = w.register_schema(rec.name, rec.encoding, rec.data)
                elif isinstance(rec, Channel) and rec.id not in channels:
                    channels[rec.id] = w.register_channel(
                        rec.topic, rec.message_encoding, schemas.get(rec.schema_id, 0), rec.metadata
                    )
                elif isinstance(rec, Message) and rec.channel_id in channels:
                    w.add_message(
                        channels[rec.channel_id], rec.log_time, rec.data, rec.publish_time, rec.sequence
                    )
                    written += 1
        except (McapError, EOFError, ValueError) as e:
            print(f"{src}: read up to the cut ({type(e).__name__})", file=sys.stderr)
        w.finish()
    print(f"wrote {dst}: {written} messages on {len(channels)} channels")
    return 0 if written else 1


if __name__ == "__main__":
    if len(sys.argv) != 3:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(sys.argv[1], sys.argv[2]))
