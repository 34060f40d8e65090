"""``letsdrive maps``: list the shipped map sets, draw one map to a PNG, or say where its
generated SUMO files are (to open them in sumo-gui or a SUMO study)."""
from __future__ import annotations

import json
import sys

from .catalog import get_map, map_sets
from .errors import ArgumentParser


def main(argv: list[str]) -> int:
    p = ArgumentParser(prog="letsdrive maps", description="List the map sets (train, test) or render a map.")
    p.add_argument("--json", action="store_true", help='print {"train": [...], "test": [...]}')
    sub = p.add_subparsers(dest="action")
    r = sub.add_parser("render", help="draw a map (roads, buildings, goals, start/goal candidates)")
    r.add_argument("name", help="map name or path to a JSON map description")
    r.add_argument("-o", "--out", default=None, help="PNG file (default NAME.png)")
    r.add_argument("--px-per-m", type=float, default=12.0, help="pixels per metre of the picture")
    w = sub.add_parser("path", help="build (if needed) a map's SUMO files and print where they are")
    w.add_argument("name", help="map name or path to a JSON map description")
    w.add_argument("--json", action="store_true", help='print {"folder": ..., "net": ..., "sumocfg": ...}')
    args = p.parse_args(argv)
    if args.action == "path":
        from .netbuild import build_network

        spec = get_map(args.name)
        folder = build_network(spec)
        paths = {"folder": str(folder), "net": str(folder / f"{spec.name}.net.xml"),
                 "sumocfg": str(folder / f"{spec.name}.sumocfg")}
        print(json.dumps(paths) if args.json else "\n".join(paths.values()))
        return 0
    if args.action == "render":
        from .render import render_map
        from .scenario import load_scenario

        spec = get_map(args.name)
        out = render_map(load_scenario(spec), args.out or f"{spec.name}.png", args.px_per_m)
        print(out)
        return 0
    sets = map_sets()
    if args.json:
        print(json.dumps(sets))
        return 0
    for name, maps in sets.items():
        print(f"{name} ({len(maps)} maps)")
        for m in maps:
            spec = get_map(m)
            widths = "/".join(f"{a.width:g}" for a in spec.arms)
            print(f"  {m:20s} {spec.family:9s} {len(spec.arms)} arms, widths {widths} m  {spec.notes}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
