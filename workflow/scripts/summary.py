# The workflow's report rule: a small summary from the JSON outputs (merge provenance, train
# report, firmware_sim report). Run by Snakemake (`snakemake` object); no trajcast code here.
import json


def load(path):
    with open(path) as f:
        return json.load(f)


prov = load(snakemake.input.provenance)  # noqa: F821 (defined by Snakemake)
train = load(snakemake.input.train)  # noqa: F821
sim = load(snakemake.input.sim)  # noqa: F821

videos = {}
bootstrap_seconds = 0.0
frames_processed = 0
for src in prov["sources"]:
    b = src.get("bootstrap") or {}
    bootstrap_seconds += float(b.get("seconds") or 0)
for seq, s in prov["sequences"].items():
    videos[seq] = {"video": s["video"], "detector": s["detector"], "shards": len(s["shards"]), "tracks": s["tracks"],
                   "complete": s["complete"]}

methods = {name: {k: m[k] for k in ("mse", "ade", "fde") if k in m} for name, m in train.get("methods", {}).items()}
summary = {
    "videos": videos,
    "tracks": prov["track_count"],
    "bootstrap_seconds_sum": round(bootstrap_seconds, 2),
    "train": {"best_method": train.get("best_method"), "methods": methods, "wall_seconds": train.get("wall_seconds")},
    "simulate": {k: sim.get(k) for k in ("frames", "forecasts", "deadline_misses", "degraded_forecasts", "latency_us",
                                         "heap_allocations_after_init", "ade", "fde")},
}
with open(snakemake.output.json, "w") as f:  # noqa: F821
    json.dump(summary, f, indent=2)
    f.write("\n")

lines = ["# trajcast workflow summary", "",
         f"{len(videos)} videos, {summary['tracks']} tracks; bootstrap wall seconds summed over shards: "
         f"{summary['bootstrap_seconds_sum']}", "", "| video | shards | tracks | complete | detector |",
         "|---|---|---|---|---|"]
for seq, v in videos.items():
    lines.append(f"| {seq} | {v['shards']} | {v['tracks']} | {v['complete']} | `{v['detector']}` |")
lines += ["", f"Training: best method {summary['train']['best_method']}", "", "| method | MSE | ADE | FDE |",
          "|---|---|---|---|"]
for name, m in sorted(methods.items()):
    lines.append("| {} | {} | {} | {} |".format(name, *(f"{m[k]:.1f}" if k in m else "" for k in ("mse", "ade", "fde"))))
s = summary["simulate"]
lines += ["", f"Firmware simulation: {s['frames']} frames, {s['forecasts']} forecasts, deadline misses "
              f"{s['deadline_misses']}, degraded {s['degraded_forecasts']}, ADE {s['ade']}, FDE {s['fde']}", ""]
with open(snakemake.output.md, "w") as f:  # noqa: F821
    f.write("\n".join(lines))
