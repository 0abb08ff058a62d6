"""Speed of the stepping API against one run (and of the kernel with its energy bookkeeping).

Run: python benchmarks/bench_simulator.py
Prints wall-clock times of a 20 s vibration-preset run: simulate(), and Simulator.step
in pieces of 0.2 s and 0.02 s (results are the same bit for bit; tests/test_simulator.py).
"""

import time


def _best(fn, repeat: int = 3) -> float:
    best = float("inf")
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t)
    return best


def main() -> None:
    from bimodal import vibration_preset
    from bimodal.simulation import simulate
    from bimodal.simulation.simulator import Simulator

    cfg = vibration_preset().replace(**{"sim.duration": 20.0})
    simulate(cfg)  # compile

    def pieces(dt: float) -> None:
        sim = Simulator(cfg)
        for _ in range(round(20.0 / dt)):
            sim.step(dt)
        sim.result()

    one = _best(lambda: simulate(cfg))
    print(f"simulate(), 20 s at dt = 1e-4 s (200 000 steps): {one:.3f} s"
          f" ({200000 / one / 1e6:.2f} M steps/s)")
    for dt in (0.2, 0.02):
        t = _best(lambda dt=dt: pieces(dt))
        print(f"Simulator.step({dt:g}) x {round(20 / dt)}: {t:.3f} s ({t / one:.2f} x one run)")


if __name__ == "__main__":
    main()
