"""Every printed table is its experiment's own: titled with task, environment and sensor; the
paper's numbers and claims (each with a verdict) only where the paper's experiment runs; the
MuJoCo loops' tables once, with their task metrics."""

from __future__ import annotations

import copy

from admittance_bench.report.aggregate import Summary
from admittance_bench.report.claims import ADMITTANCE_CLAIMS, TRACKING_CLAIMS, WITHIN
from admittance_bench.report.comparison import comparison_tables

CONFIG = {
    "env": {"name": "paper", "rate": 1.0},
    "sensor": {"name": "ideal"},
    "admittance": {"S": 1.0, "R": 1.0, "G": 0.98},
    "experiment": {"tracking": {"amplitude_rad": 1.0, "time_scale_s": 10.0, "joint": "right_s1"}},
}
LQR = {"controller": "lqr", "cost": 2.0, "force_rms_N": 1.0, "force_final_abs_N": 0.1,
       "cost_ratio": 1.0, "gain_final": [0.3, -0.5]}  # fmt: skip
CRITIC = {"controller": "critic", "cost": 3.0, "force_rms_N": 2.0, "force_final_abs_N": 0.2,
          "cost_ratio": 1.25, "gain_rel_error_mean": 0.3, "gain_sign_agreement": 0.9,
          "gain_norm_rel_error_mean": 0.05, "greedy_force_rms_N": 1.2,
          "greedy_force_final_abs_N": 0.05}  # fmt: skip
PAPER = {
    "metrics_version": 2, "experiment": "paper", "seed": 0, "status": "ok", "config": CONFIG,
    "tracking": {
        "baseline": {"controller": "rbfnn", "max_abs_error_rad": 0.04, "approx_error_mean": 0.2,
                     "nodes_initial": 256, "nodes_final": 256, "eval_start_s": 5.0},
        "proposed": {"controller": "prbfnn", "max_abs_error_rad": 0.016,
                     "approx_error_mean": -0.1, "nodes_initial": 256, "nodes_final": 163,
                     "eval_start_s": 5.0},
    },
    "admittance": {"baseline": LQR, "proposed": CRITIC},
}  # fmt: skip


def _verdicts(text: str) -> dict[str, tuple[str, str]]:
    """claim text -> (our number cell, verdict) of the claims tables."""
    out = {}
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip("|").split("|")]
        if len(cells) == 5 and cells[4].startswith("**"):
            out[cells[1]] = (cells[2], cells[4].strip("*"))
    return out


def test_each_claim_gets_a_verdict_from_its_number_and_threshold() -> None:
    verdicts = _verdicts(comparison_tables(PAPER))
    assert len(verdicts) == len(TRACKING_CLAIMS) + len(ADMITTANCE_CLAIMS)
    by_figure = {c.text: c for c in (*TRACKING_CLAIMS, *ADMITTANCE_CLAIMS)}
    # PRBFNN at exactly its bound 0.016 holds (within); RBFNN's 0.04 > 0.037 does not
    assert verdicts[TRACKING_CLAIMS[0].text][1] == "holds"
    assert verdicts[TRACKING_CLAIMS[1].text] == ("0.04 (RBFNN max abs(q_d − q) [rad])",
                                                 "does not hold")  # fmt: skip
    assert verdicts[TRACKING_CLAIMS[2].text][0].startswith("0.4 ")  # 0.016 / 0.04
    assert verdicts[TRACKING_CLAIMS[3].text][0].startswith("0.5 ")  # abs(-0.1) / 0.2
    fig13, fig14, fig15, fig16 = ADMITTANCE_CLAIMS
    assert verdicts[fig13.text] == ("—", "not measured") == verdicts[fig14.text]
    assert verdicts[fig15.text][1] == "does not hold"  # greedy 1.2 vs 1.0: 20 % > 10 %
    assert verdicts[fig16.text][1] == "holds"  # 0.05 <= 0.1
    assert fig16.threshold == WITHIN == by_figure[fig16.text].threshold
    # a number the run lacks is not measured, not a pass
    without = copy.deepcopy(PAPER)
    del without["admittance"]["proposed"]["gain_norm_rel_error_mean"]
    assert _verdicts(comparison_tables(without))[fig16.text] == ("—", "not measured")


def test_claims_get_their_verdicts_from_a_reports_group_means() -> None:
    """The report passes means over seeds (Summary): a claim is judged on the mean, as on one
    run's number, not left 'not measured'."""
    means = copy.deepcopy(PAPER)
    for loop in ("tracking", "admittance"):
        for block in means[loop].values():
            for key, value in block.items():
                if isinstance(value, int | float) and not isinstance(value, bool):
                    block[key] = Summary(float(value), 0.001, 3)
    one_run, over_seeds = _verdicts(comparison_tables(PAPER)), _verdicts(comparison_tables(means))
    assert {k: v[1] for k, v in over_seeds.items()} == {k: v[1] for k, v in one_run.items()}
    assert over_seeds[TRACKING_CLAIMS[1].text][1] == "does not hold"  # mean 0.04 > 0.037


def test_titles_name_the_environment_its_rate_and_the_sensor_and_no_paper_elsewhere() -> None:
    text = comparison_tables(PAPER)
    assert "### Sec. IV-B: outer loop on model (4), critic learning vs LQR — env=paper (eq. (76))"\
        ", sensor=ideal" in text  # fmt: skip
    assert "paper figure" in text and "The paper's claims (Sec. IV-A)" in text
    slow = copy.deepcopy(PAPER)
    slow["config"]["env"] = {"name": "slow", "rate": 0.4}
    slow["config"]["sensor"] = {"name": "wrist_ft"}
    text = comparison_tables(slow)
    assert "critic learning vs LQR — env=slow, env.rate=0.4, sensor=wrist_ft" in text
    assert "joint s1 tracks q_d = sin(t/10) — sensor=wrist_ft" in text
    assert "paper figure" not in text and "claim" not in text and "(paper)" not in text


def test_the_iv_b_table_leads_with_the_answer_and_labels_the_exploration() -> None:
    text = comparison_tables(PAPER).split("### Sec. IV-B", 1)[1]
    rows = [line.split("|")[1].strip() for line in text.splitlines() if line.startswith("| ")]
    assert rows[0] == "quantity" and rows[1] == "---"
    assert rows[2].startswith("gain error ‖ι − ι_lqr‖/‖ι_lqr‖ against (27), mean")
    assert rows[4].startswith("gain sign agreement") and rows[5].startswith("greedy cost ratio")
    assert rows[6].startswith("final force abs(f), greedy replay")
    cost = next(line for line in text.splitlines() if "as run / LQR's in the same run" in line)
    assert "| 1.5 | 1 |" in cost  # 3 / 2, the LQR itself 1
    assert "cost (57) Σ χᵀS̄χ + fᵀRf, as run (with exploration)" in text


def test_a_mujoco_loop_prints_one_table_of_its_stacks_with_its_task_metrics() -> None:
    stack = {
        "admittance": {"baseline": dict(LQR, model_replay=None),
                       "proposed": dict(CRITIC, model_replay="unstable",
                                        model_replay_cost_ratio=None)},
        "tracking": {"baseline": {"controller": "rbfnn", "rms_error_rad": 0.01},
                     "proposed": {"controller": "prbfnn", "rms_error_rad": 0.005}},
        "task": {"baseline": {"outer": "lqr", "inner": "rbfnn", "path_error_rms_m": 0.02},
                 "proposed": {"outer": "critic", "inner": "prbfnn", "path_error_rms_m": 0.01}},
    }  # fmt: skip
    metrics = {"metrics_version": 2, "experiment": "press3d", "seed": 0, "status": "ok",
               "config": CONFIG, "press3d": stack, "admittance": stack["admittance"],
               "tracking": stack["tracking"]}  # fmt: skip
    text = comparison_tables(metrics)
    headings = [line for line in text.splitlines() if line.startswith("###")]
    assert headings == [
        "### press3d: the hand presses a compliant surface with all seven joints (MuJoCo), "
        "critic + PRBFNN vs LQR + RBFNN — env=paper (eq. (76)), sensor=ideal"
    ]
    assert "| path error along the surface, RMS [m] | 0.01 | 0.02 |" in text
    assert "| the gains replayed on model (4) | unstable | n/a |" in text
    assert "Sec. IV" not in text and "paper figure" not in text
    # the paper's run: each part's table once, each titled
    full = dict(PAPER, full_stack={k: stack[k] for k in ("admittance", "tracking")})
    headings = [line for line in comparison_tables(full).splitlines() if line.startswith("###")]
    assert len(headings) == len(set(headings)) == 3
    assert [h.split(":")[0] for h in headings] == ["### Sec. IV-A", "### Sec. IV-B", "### Fig. 1"]
