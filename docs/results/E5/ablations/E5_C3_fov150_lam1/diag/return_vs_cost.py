#!/usr/bin/env python3
"""Least-squares fit of episode return on episode cost over the E5 C3 fov150 runs' greedy
evaluations (the episodes that reach the end), from the repository root:
    python3 docs/results/E5/ablations/E5_C3_fov150_lam1/diag/return_vs_cost.py
Standard library only."""
import glob
import json

FILES = sorted(
    glob.glob("docs/results/E5/ablations/E5_C3_fov150/runs/*/eval_C3.json")
    + glob.glob("docs/results/E5/ablations/E5_C3_fov150_lppo/runs/*/eval_C3.json")
    + glob.glob("docs/results/E5/ablations/E5_C3_fov150_lam1/runs/*/eval_C3.json")
    + glob.glob("docs/results/E5/ablations/E5_C3_fov150_ppo/runs/*/eval_C3.json"))

points, lengths, runs = [], [], 0
for path in FILES:
    reached = [e for e in json.load(open(path))["per_episode"] if e["success"] == 1]
    runs += bool(reached)
    points += [(e["cost"], e["return"]) for e in reached]
    lengths += [e["length"] for e in reached]
if not points:
    raise SystemExit("return_vs_cost.py: no evaluation episodes found (run it from the repository root)")

n = len(points)
mean_c = sum(c for c, _ in points) / n
mean_r = sum(r for _, r in points) / n
sxx = sum((c - mean_c) ** 2 for c, _ in points)
sxy = sum((c - mean_c) * (r - mean_r) for c, r in points)
syy = sum((r - mean_r) ** 2 for _, r in points)
slope = sxy / sxx
intercept = mean_r - slope * mean_c
residual = max(abs(r - intercept - slope * c) for c, r in points)
print(f"{n} episodes of {runs} runs that reach the end: return = {intercept:.3f} + ({slope:.5f}) x cost, "
      f"r = {sxy / (sxx * syy) ** 0.5:.4f}, largest residual {residual:.3f}; "
      f"cost {min(c for c, _ in points):.0f}-{max(c for c, _ in points):.0f}, "
      f"length {min(lengths)}-{max(lengths)} steps")
