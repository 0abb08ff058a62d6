"""A scripted (hand-written, untrained) policy through the Gymnasium environment.

Crawl at F_Md = 2 N until the target is 8 cm away (braking from that speed coasts a few
cm), brake, let the robot come to rest and creep the rest of the way with short gentle
pulses; past the target it only brakes. Needs the ``rl`` extra
(``pip install 'bimodal[rl]'``).

Run: python examples/scripted_policy.py [OUT_DIR]
(default OUT_DIR: examples-out/scripted_policy/)
"""

import csv
import sys
from pathlib import Path

import gymnasium as gym  # registers bimodal/Bimodal-v0 (bimodal's entry point)

out = Path(sys.argv[1] if len(sys.argv) > 1 else "examples-out/scripted_policy")
out.mkdir(parents=True, exist_ok=True)

# a policy written in newtons: the physical action box (a learner takes the normalized one)
env = gym.make("bimodal/Bimodal-v0", target=0.3, decision_interval=1.0, max_time=90.0,
               reward="energy", tolerance=0.01, action_units="physical")
obs, info = env.reset(seed=1)
rows = []
total = 0.0
pulse = 0
while True:
    remaining, speed, omega_m = obs[0], float(abs(obs[3])), obs[6]
    if remaining > 0.08:
        action = [2.0, 0.003, 0.0]            # crawl (F_Md 2 N, gentle ramp)
    elif remaining < 0.0 or omega_m > 1.0 or speed > 1e-3:
        action = [0.0, 0.003, 1.0]            # brake, then wait for rest
    else:
        pulse += 1
        action = [0.5, 0.003, 0.0]            # a short gentle pulse (braked next step)
    obs, reward, terminated, truncated, info = env.step(action)
    total += reward
    rows.append({"t": info["t"], "x": info["x"], "remaining": float(obs[0]),
                 "omega_M": float(obs[6]), "F_Md": action[0], "T_Md": action[1],
                 "brake": action[2], "reward": reward, "energy_J": info["energy_J"]})
    if terminated or truncated:
        break
with (out / "episode.csv").open("w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
end = info["reason"] or ("time limit" if truncated else "")
print(f"{len(rows)} decisions, {info['t']:.1f} s: travelled {info['x'] * 100:.1f} cm of 30 cm"
      f" ({end}), energy {info['energy_J']:.3f} J, return {total:.3f}, {pulse} pulses")
print(f"wrote {out}/episode.csv")
