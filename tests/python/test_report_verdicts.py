"""REPORT.md's verdicts follow the run's numbers against the criterion the report states."""

from __future__ import annotations

from hexapilot.studies.reproduce import report


def _rec(late: float, status: str = "ok") -> dict:
    return {
        "status": status,
        "failure_time_s": 1.0,
        "max_error": {"z_m": late},
        "max_error_after_first_period": {"position_m": late, "rotation_deg": 0.0},
    }


def _row(nct: float, ctc: float, robust: float, status: str = "ok") -> str:
    s = {
        "mass_robustness": {
            "nct_5kg": _rec(nct, status),
            "ctc_5kg": _rec(ctc),
            "robust_5kg": _rec(robust),
        }
    }
    (row,) = report._robust_claim(s)
    return row.split(" | ")[-2]


def test_a_large_late_error_on_an_ok_run_does_not_track():
    # a case seen in a run: 0.12 m of error on path 1 (0.1 m amplitude), status ok, better than CTC
    assert _row(0.12, 0.19, 0.15) == "no"
    assert _row(0.12, 0.19, 0.004) == "no, but robust-tuned NCT does"
    assert _row(0.004, 0.19, 0.15, status="workspace") == "no"


def test_tracking_verdicts_follow_the_stated_criterion():
    assert report.TRACKS == 0.01
    assert _row(0.004, 0.02, 0.02) == "yes, and better than CTC"
    assert _row(0.004, 0.001, 0.02) == "yes, but CTC tracks closer"
    assert _row(0.0101, 0.001, 0.02) == "no"
    (row,) = report._robust_claim(
        {"mass_robustness": {k: _rec(0.12) for k in ("nct_5kg", "ctc_5kg", "robust_5kg")}}
    )
    assert "< 1 cm" in row  # the criterion is in the row


def test_energy_verdict_is_computed():
    we = {"max_abs_W_minus_dE_J": 1.0, "max_abs_dE_J": 10.0, "relative": 0.1}
    (row,) = report._energy_claim({"work_energy": we})
    assert row.split(" | ")[-2] == "no"
    we = dict(we, relative=1e-6)
    (row,) = report._energy_claim({"work_energy": we})
    assert row.split(" | ")[-2] == "yes"


def _payload(late: float, rel: float, holds: bool = True) -> dict:
    return {
        "payload": {
            "verdicts": [
                {"claim": "c", "criterion": "late error < 1 cm", "holds": holds, "evidence": "e"}
            ],
            "adaptive_ctc": {
                "plant_mass_kg": 5.0,
                "late_error_m": late,
                "mass_estimate_final_kg": 5.0 * (1 + rel),
                "mass_estimate_relative_error": rel,
                "tolerance": 0.05,
                "within_tolerance_from_s": 0.4,
            },
        }
    }


def test_payload_verdicts_follow_the_numbers():
    verdict, adaptive = report._payload_claims(_payload(1e-6, 0.001))
    assert verdict.split(" | ")[-2] == "yes" and adaptive.split(" | ")[-2] == "yes"
    assert "late error 1e-06 m" in adaptive and "{" not in adaptive  # the numbers are written
    verdict, adaptive = report._payload_claims(_payload(2e-3, 0.001, holds=False))
    assert verdict.split(" | ")[-2] == "no" and adaptive.split(" | ")[-2] == "no"
    _, adaptive = report._payload_claims(_payload(1e-6, 0.08))
    assert adaptive.split(" | ")[-2] == "no"
    _, adaptive = report._payload_claims(_payload(None, 0.001))  # a failed run (JSON null)
    assert adaptive.split(" | ")[-2] == "no"
