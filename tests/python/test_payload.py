"""The payload comparison: verdicts computed from numbers, identifiability from the regressor."""

from __future__ import annotations

import numpy as np

import hexapilot as hp
from hexapilot.studies import payload

MASSES = np.array([1.5, 3.0, 4.5, 5.0, 8.0])


def test_verdict_says_no_for_a_sag_that_is_not_tracking():
    # A case seen in a run: NCT "ok" at 5 kg with a 0.12 m error must not read as tracking.
    late = {
        "nct": [1e-4, 1e-3, 0.05, 0.12, 0.3],
        "neuro_fuzzy": [1e-4, 2e-3, 5e-3, 0.02, np.inf],
    }
    v = payload.claim_verdicts(MASSES, late, 1.5)
    assert [x.answer for x in v] == ["yes", "no", "no"]
    assert "0.12" in v[1].evidence


def test_verdicts_can_say_yes_and_count_failed_runs_as_not_tracking():
    late = {
        "nct": [1e-4, 1e-3, 2e-3, 3e-3, 9e-3],
        "neuro_fuzzy": [1e-4, 2e-3, 5e-3, np.inf, np.inf],
    }
    v = payload.claim_verdicts(MASSES, late, 1.5)
    assert [x.answer for x in v] == ["yes", "yes", "yes"]
    # Tracking above a 3 kg discrepancy refutes the first claim.
    late["neuro_fuzzy"] = [1e-4, 2e-3, 5e-3, 8e-3, 0.5]
    assert payload.claim_verdicts(MASSES, late, 1.5)[0].answer == "no"


def test_heave_excites_mass_and_horizontal_first_moments_only():
    # Path 1 and the step move along z without rotating: omega = alpha = 0, so m c_z and the
    # inertia never enter (Y's columns vanish); gravity and z_ddot excite m, and the roll and
    # pitch moments of g m c_x, g m c_y excite the horizontal first moments.
    model = hp.Platform()
    for path in ("path1", "step"):
        ex = payload.excitation(model, path)
        assert ex["excited"] == ["m", "mc_x", "mc_y"], path
        assert ex["combined"]


def test_compare_payloads_small(tmp_path):
    s = payload.compare_payloads(
        masses=[1.5, 5.0],
        paths=("path1",),
        controllers=("nct", "adaptive_ctc", "neuro_fuzzy"),
    )
    assert s.late_error[("path1", "centred", "adaptive_ctc")].shape == (2,)
    assert len(s.verdicts) == 3 and all(v.answer in ("yes", "no") for v in s.verdicts)
    # The adaptive CTC's claim (docs/adaptive.md), with a margin: < 1 mm at 5 kg.
    assert s.late_error[("path1", "centred", "adaptive_ctc")][1] < 1e-3
    _t, m = s.mass_estimate["path1"]
    assert abs(m[-1] - 5.0) < 0.05 * 5.0
    assert "| path1 |" in payload.payload_table(s)
    files = payload.payload_figures(s, tmp_path)
    assert all(f.exists() for f in files) and len(files) == 3


def test_payload_plant_adds_a_body():
    # Platform (1.5 kg, COM at the origin) + a 3.5 kg payload at c: COM = 3.5 c / 5, and the
    # inertia about the new COM by the parallel-axis theorem on both bodies.
    model = hp.Platform()
    c = np.array([0.03, 0.0, 0.05])
    p = payload.payload_plant(model, 5.0, c)
    assert p.platform_mass == 5.0
    np.testing.assert_allclose(p.platform_com, 3.5 * c / 5.0, atol=1e-15)
    I0 = np.asarray(model.platform_inertia)

    def shift(m, d):
        return m * (d @ d * np.eye(3) - np.outer(d, d))

    expected = I0 + shift(1.5, -p.platform_com) + I0 * 3.5 / 1.5 + shift(3.5, c - p.platform_com)
    np.testing.assert_allclose(p.platform_inertia, expected, atol=1e-15)
