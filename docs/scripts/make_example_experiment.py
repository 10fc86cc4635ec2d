"""Write the example experiment shipped with cdpr (SYNTHETIC data, a known truth, fixed seeds).

Run from the repository's root: ``python docs/scripts/make_example_experiment.py``. It writes
``cdpr/identify/data/synthetic_prototype_up.csv`` and ``..._down.csv``: the paper's prototype
(example ``sensors2018_prototype``) swept up and down at 18 mm/s, sampled every 0.025 s, with a
truth that differs from the example (EA_B, kA and a zeroing offset of the lA encoder, written in
each file's header without '=', which would make a header line a key) and read by the
prototype's encoders with 0.2 mm of white noise on lA and lE. These are not measurements: they
let ``cdpr identify`` be tried on files that exist.
"""

from __future__ import annotations

from pathlib import Path

from cdpr.identify import paper_sweep, synthetic_experiment
from cdpr.io.examples import load_example
from cdpr.sensors import Sensors, lx_ep_40, winch_encoder

OUT = Path(__file__).resolve().parents[2] / "cdpr" / "identify" / "data"
#: The truth the readings come from (SI units) and the encoders' noise [m].
TRUTH = {"EA_B": 950.0, "kA": 47.0}
LA_OFFSET = 2e-3
NOISE = 2e-4
SEEDS = {"up": 1, "down": 2}


def main(out: Path = OUT) -> None:
    """Write the two CSV files (into ``out``) with a header naming them synthetic, with their truth."""
    model = load_example("sensors2018_prototype")
    truth = model.replace_actuator(**TRUTH)
    sensors = Sensors(winch_encoder(), lx_ep_40("lA", offset=LA_OFFSET, noise_sd=NOISE),
                      lx_ep_40("lE", noise_sd=NOISE))
    for direction, seed in SEEDS.items():
        run = synthetic_experiment(truth, paper_sweep(direction), sensors, seed=seed,
                                   name=f"synthetic_{direction}")
        path = Path(out) / f"synthetic_prototype_{direction}.csv"
        run.experiment.save_csv(path)
        body = path.read_text(encoding="utf-8").splitlines()
        header = [
            body[0],
            "# SYNTHETIC DATA, not a measurement: written by docs/scripts/make_example_experiment.py",
            f"# truth: sensors2018_prototype with EA_B {TRUTH['EA_B']} N and kA {TRUTH['kA']} N/m,",
            f"# lA encoder offset {LA_OFFSET} m; white noise sd {NOISE} m on lA and lE; sweep"
            f" {direction}, seed {seed}",
        ]
        path.write_text("\n".join(header + body[1:]) + "\n", encoding="utf-8")
        print(path, run.experiment.n_samples, "samples")


if __name__ == "__main__":
    main()
