#!/usr/bin/env python3
import artveh_env; artveh_env.enter()  # noqa: E702,I001 - must run first: re-executes in the project env

"""linearisation_table.py [--fidelity thesis|extended] [--design-speeds centre|thesis|all] [--alpha-rule RULE]
                          [--rear coupled|constant] [--radius R]

--fidelity sets the design speeds and the alpha rule of that configuration
(artveh_model.scenario.fidelity); the report (reproduce_thesis) prints both.

Paper C's controllers: their design speeds per configuration, and the thesis' input column B
beside the linearisation of the slip plant we simulate (eq 2.18) at each controller's nominal
steady state (``artveh_mpc.linearisation``). Columns: controller, design speed v0, beta0,
alpha0 (the bank's), the plant's gamma0 and alpha there, then B's e_d, e_h and ec_hat rows for
the thesis and the plant, the thesis' (beta - alpha) term and the ratio of the curvature gains.
"""

import argparse

from artveh_model.params import VehicleParams
from artveh_model.scenario import ControllerConfig
from artveh_model.scenario.fidelity import FIDELITIES, resolve_section
from artveh_mpc.bank import ALPHA_RULES, DESIGN_SPEED_RULES, SPEED_BAND_RULES, bank_specs
from artveh_mpc.linearisation import linearisation_rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Paper C design speeds; thesis B vs the simulated plant's B.")
    ap.add_argument("--fidelity", choices=FIDELITIES, default=None,
                    help="design speeds and alpha rule of this configuration (overrides the two options below)")
    ap.add_argument("--design-speeds", choices=[*DESIGN_SPEED_RULES, "all"], default="all")
    ap.add_argument("--alpha-rule", choices=ALPHA_RULES, default="coupled")
    ap.add_argument("--rear", choices=["coupled", "constant"], default="coupled")
    ap.add_argument("--radius", type=float, default=0.0, help="nominal turn radius [m]; 0: straight course")
    args = ap.parse_args(argv)
    if args.fidelity is not None:
        cfg = resolve_section("controller", ControllerConfig(), args.fidelity)
        args.design_speeds, args.alpha_rule = cfg.design_speed_rule, cfg.alpha_rule
    p = VehicleParams(0.6, 0.8)
    kappa = 1.0 / args.radius if args.radius > 0 else 0.0
    rules = DESIGN_SPEED_RULES if args.design_speeds == "all" else (args.design_speeds,)
    print("Paper C design speeds [m/s] per configuration (controllers 1..12), and which controllers the "
          "selector's speed bands give at the scenario's 1, 2 and 3 m/s:")
    for rule in rules:
        for bands in SPEED_BAND_RULES:
            specs = bank_specs("paper_c", p, design_speed_rule=rule, speed_bands=bands)
            picks = {v: [s.index for s in specs if s.region.speed.contains(v)] for v in (1.0, 2.0, 3.0)}
            print(f"  design {rule:6s} bands {bands:12s}: " + " ".join(f"{s.v0:g}" for s in specs) + " | "
                  + "; ".join(f"{v:g} m/s -> {ix[0]}-{ix[-1]} (v0 {specs[ix[0] - 1].v0:g})" for v, ix in picks.items()))
    for rule in rules:
        print(f"\nB of the thesis vs the simulated plant (design speeds {rule}, alpha rule {args.alpha_rule}, "
              f"plant rear slip {args.rear}, nominal turn {'straight' if kappa == 0 else f'R = {args.radius:g} m'}); "
              "l1 = 0.6, l2 = 0.8 m")
        print(f"{'MPC':>3} {'v0':>4} {'beta0':>6} {'alpha0':>7} {'gamma0':>7} {'alpha_p':>7} | "
              f"{'th B_ed':>7} {'th B_eh':>7} {'th B_ec':>7} | {'pl B_ed':>7} {'pl B_eh':>7} {'pl B_ec':>7} | "
              f"{'beta-alpha':>10} {'B_ec pl/th':>10}")
        for r in linearisation_rows(p, rule, args.alpha_rule, args.rear, kappa):
            t, q = r.thesis_b, r.plant_b
            print(f"{r.index:>3} {r.v0:>4g} {r.beta0:>6.3f} {r.alpha0:>7.4f} {r.gamma0:>7.4f} {r.alpha_plant:>7.4f} | "
                  f"{t[0]:>7.4f} {t[1]:>7.4f} {t[2]:>7.4f} | {q[0]:>7.4f} {q[1]:>7.4f} {q[2]:>7.4f} | "
                  f"{r.slip_term:>10.4f} {q[2] / t[2]:>10.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
