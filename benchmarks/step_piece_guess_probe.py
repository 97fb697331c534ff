"""Which terrain pieces the MPC's horizon guesses on a step, under full physics: runs the
scenario as benchmarks/jump_diagnosis.py does, with `step_guess.step_spec_guess` wrapped,
and prints per MPC spec built in the run (every `--every`-th) the measured CoM x and v_x,
the fixed first foothold (None: not standing), and each horizon step's guessed foothold x
before and after `step_spec_guess` (Eq. 15's pieces follow the second: a pair's feet at
x ± 0.3 m, below or above the edge). First line: the long-term plan's footholds' x.

Example:
  python benchmarks/step_piece_guess_probe.py --scenario step_transition --duration 4.3
  python benchmarks/step_piece_guess_probe.py --scenario step_transition --duration 4.3 \
      --scenario_text "{mpc: {step_pieces_from_plan: true}}"
"""

from __future__ import annotations

import numpy as np
from jump_diagnosis import diagnosis_case, diagnosis_parser, record

from drake_locomotion.reactive import mpc_spec


def main(argv=None) -> int:
    parser = diagnosis_parser(__doc__, 4.3, gains=False)
    parser.add_argument("--every", type=int, default=1)
    args = parser.parse_args(argv)
    scenario, plan = diagnosis_case(args)
    rows = []
    original = mpc_spec.step_spec_guess

    def wrapped(spec, fixed, previous, planned=None):
        out = original(spec, fixed, previous, planned)
        rows.append(
            (
                float(spec.initial_position[0]),
                float(spec.initial_velocity[0]),
                None if fixed is None else float(fixed[0]),
                np.round(spec.guess_footholds[:, 0], 3).tolist(),
                np.round(out[:, 0], 3).tolist(),
            )
        )
        return out

    mpc_spec.step_spec_guess = wrapped
    try:
        log = record(scenario, plan, args.duration, playback=False)
    finally:
        mpc_spec.step_spec_guess = original
    print("plan footholds x", np.round(np.asarray(plan.footholds)[:, 0], 3).tolist())
    print(log["fell"] or f"no fall in {args.duration} s")
    # The run's own specs: after the last restart from the start (a CoM jump back).
    start = max((i for i in range(1, len(rows)) if rows[i][0] < rows[i - 1][0] - 0.5), default=0)
    for i, (cx, vx, fixed, raw, moved) in enumerate(rows[start:]):
        if i % args.every == 0:
            fx = "None" if fixed is None else f"{fixed:.3f}"
            print(f"{i} c_x {cx:.3f} v_x {vx:+.2f} fixed {fx} guess {raw} -> {moved}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
