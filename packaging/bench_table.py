#!/usr/bin/env python3
"""Renders the JSON of `tilam bench registration --json FILE` as the Markdown tables of the README.

Usage: packaging/bench_table.py FILE.json
"""
import json
import sys

SHOWN = ["tilam-gicp", "tilam-gicp-cached", "tilam-p2plane", "tilam-p2p", "pcl-icp-full", "pcl-icp-voxel",
         "pcl-gicp-full", "pcl-gicp-voxel", "open3d-p2plane-voxel", "open3d-gicp-voxel"]


def main(path):
    doc = json.load(open(path))
    cases = doc["cases"]
    print("| method | " + " | ".join(c["name"] for c in cases) + " |")
    print("| --- |" + " --- |" * len(cases))
    for name in SHOWN:
        cells = []
        for c in cases:
            m = next((m for m in c["methods"] if m["method"] == name), None)
            if m is None or "error" in m:
                cells.append("–")
                continue
            e = m["error_vs_reference"]
            t = m["median_s"]
            time = f"{t * 1e3:.0f} ms" if t < 10 else f"{t:.1f} s"
            mark = "" if m["accurate"] else " ✗"
            cells.append(f"{time} · {e['translation_m'] * 100:.1f} cm {e['rotation_deg']:.2f}°{mark}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print()
    print("| case | points (target/source) | tilam-gicp vs pcl-gicp-full | vs fastest PCL within 3 cm / 0.3° |")
    print("| --- | --- | --- | --- |")
    for c in cases:
        s = c["summary"]
        full = f"{s['speedup_vs_pcl_gicp_full']:.0f}× faster" if "speedup_vs_pcl_gicp_full" in s else "–"
        if s.get("fastest_accurate_pcl"):
            fastest = f"{s['speedup_vs_fastest_accurate_pcl']:.0f}× faster than {s['fastest_accurate_pcl']}"
        else:
            fastest = "no PCL run meets the bar"
        print(f"| {c['name']} | {c['target_points']}/{c['source_points']} | {full} | {fastest} |")
    if "scaling" in doc and "sizes" in doc["scaling"]:
        print()
        print("| input points | after reduction | tilam-gicp median |")
        print("| --- | --- | --- |")
        for row in doc["scaling"]["sizes"]:
            if "median_s" in row:
                print(f"| {row['points']} | {row['reduced_source_points']} | {row['median_s'] * 1e3:.0f} ms |")
        if "exponent" in doc["scaling"]:
            print(f"\nTime grows as n^{doc['scaling']['exponent']:.2f} over this range.")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.stderr.write(__doc__)
        sys.exit(2)
    main(sys.argv[1])
