#!/usr/bin/env python3
"""Writes the generated blocks of README.md and docs/*.md (`make docs`).

Two kinds of block, each between HTML comments that stay in the page:

    <!-- include FILE -->            FILE's text as it is: the Markdown that `bumpbake bench`
    ...                              and `bumpbake report` wrote beside their JSON, with the
    <!-- end include -->             command, commit, machine and device at its head.

    <!-- summary: BENCH REPORT -->   README's "how fast, how accurate" table, computed here
    ...                              from the benchmark's and the report's JSON it names.
    <!-- end summary -->

With --check nothing is written: it exits 1 and names each block that differs, which is what
tests/docs.rs runs. Standard library only.
"""

import json
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
INCLUDE = re.compile(r"(<!-- include (\S+) -->\n)(.*?)(<!-- end include -->)", re.S)
SUMMARY = re.compile(r"(<!-- summary: ([^>]*?) -->\n)(.*?)(<!-- end summary -->)", re.S)


def pages():
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


MAKERS = {
    "bench/results.md": "make bench",
    "bench/mesh.md": "make bench-mesh",
    "bench/layers.md": "make bench-layers",
    "bench/decode.md": "make bench-decode",
    "bench/codecs.md": "make bench-codecs",
    "bench/ao.md": "make bench-ao",
    "bench/transfer.md": "make bench-transfer",
    "bench/python.md": "make bench-python",
    "docs/report/report.md": "make report",
    "docs/report/stress.md": "make stress",
}


def include(match):
    path = ROOT / match.group(2)
    if not path.exists():
        sys.exit(f"{match.group(2)} does not exist: `{MAKERS.get(match.group(2), 'its command')}` writes it")
    body = path.read_text()
    return match.group(1) + body.rstrip("\n") + "\n" + match.group(4)


def load(path):
    return json.loads((ROOT / path).read_text())


def commit_of(results):
    p = results.get("provenance", {})
    return f"`{p.get('commit', 'unknown')}`, {p.get('date', '?')}"


def summary_table(bench_json, report_json):
    bench = load(bench_json)
    report = load(report_json)
    rows = []
    for z in bench["sizes"]:
        if z["size"] >= 4096:
            rows.append(
                (
                    f"bake {'an' if str(z['size']).startswith('8') else 'a'} {z['size']}² 16-bit PNG to an f16 EXR and a 16-bit PNG, the whole command",
                    f"{z['total']['median']:.2f} s ({z['mpx_per_s']:.1f} Mpx/s)",
                    "benchmark.md",
                )
            )
    peers = bench.get("peers", [])
    for size in sorted({p["size"] for p in peers}):
        for kind in ("terrain", "smooth"):
            same = [p for p in peers if p["size"] == size and p["map"] == kind and p["output"] == "8-bit PNG"]
            mine = [p for p in same if p["tool"] == "bumpbake"]
            others = [p for p in same if p["tool"] != "bumpbake"]
            if mine and others:
                best = min(others, key=lambda p: p["seconds"]["median"])
                ratio = mine[0]["seconds"]["median"] / best["seconds"]["median"]
                rows.append(
                    (
                        f"8-bit PNG bake, {size}² {kind}, against the fastest other baker",
                        f"{ratio:.2f}× the time of {best['tool']}",
                        "benchmark.md",
                    )
                )
    startup = bench.get("startup")
    if startup:
        pr = startup["processes"]
        rows.append(
            (
                "start-up: a 256² bake against `bumpbake devices`, whole processes",
                f"{pr['bake']['median'] * 1e3:.0f} ms against {pr['devices']['median'] * 1e3:.0f} ms ({pr['ratio']:.2f}×)",
                "benchmark.md",
            )
        )
    for b in bench.get("bc5", []):
        if b["pipeline"].startswith("bumpbake -o") and b.get("f32_mean") is not None:
            two = [x for x in bench["bc5"] if x["size"] == b["size"] and "nvcompress -normal" in x["pipeline"]]
            if two:
                rows.append(
                    (
                        f"BC5 DDS with mips, {b['size']}²: level 0's mean angle to bumpbake's f32 normals,"
                        " against bumpbake's 8-bit PNG then `nvcompress -normal -bc5`",
                        f"{b['f32_mean']:.3f}° against {two[0]['f32_mean']:.3f}°, in {b['seconds']['median'] / two[0]['seconds']['median']:.2f}× its time",
                        "benchmark.md",
                    )
                )
            break
    summary = {(r["depth"], r["kernel"], r["precision"]): r for r in report["summary"]}

    def rms(depth, kernel, key="rms_sin32"):
        return summary[(depth, kernel, "exr-f32")][key]

    rows.append(
        (
            "RMS angle error, 16-bit heights, sinusoid λ = 32 at 45°, EXR f32: `central4` / `sobel`",
            f"{rms('16-bit', 'central4'):.4f}° / {rms('16-bit', 'sobel'):.3f}°",
            "report.md",
        )
    )
    rows.append(
        (
            "the same on 8-bit heights: `scharr` / `central4`",
            f"{rms('8-bit', 'scharr'):.3f}° / {rms('8-bit', 'central4'):.3f}°",
            "report.md",
        )
    )
    rows.append(
        (
            "RMS angle error pooled over every field, 16-bit heights: `central4` / `sobel`",
            f"{rms('16-bit', 'central4', 'rms_all'):.2f}° / {rms('16-bit', 'sobel', 'rms_all'):.2f}°",
            "report.md",
        )
    )
    out = "| what | measured | numbers |\n|---|---|---|\n"
    for what, value, page in rows:
        out += f"| {what} | {value} | [{page[:-3]}](docs/{page}) |\n"
    out += (
        f"\nThe benchmark ran at commit {commit_of(bench)} on {bench.get('machine', '?')};"
        f" the report at commit {commit_of(report)}.\n"
    )
    return out


def summary(match):
    bench_json, report_json = match.group(2).split()
    return match.group(1) + summary_table(bench_json, report_json) + match.group(4)


def main():
    check = "--check" in sys.argv[1:]
    stale = []
    for page in pages():
        text = page.read_text()
        new = INCLUDE.sub(include, text)
        if SUMMARY.search(new):
            new = SUMMARY.sub(summary, new)
        if new != text:
            stale.append(page.relative_to(ROOT))
            if not check:
                page.write_text(new)
    if check and stale:
        print("stale generated blocks (run `make docs`):", ", ".join(map(str, stale)))
        return 1
    for p in stale:
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
