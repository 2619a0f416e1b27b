"""One schema of the node's parameters: the docs list it, and the defaults it states are the ones used."""

from __future__ import annotations

from dataclasses import fields

from snake_statics_core.app.estimator import EstimatorSettings
from snake_statics_core.io.parameters import ESTIMATOR, NODE, PARAMETERS, ROBOT, default, markdown_table
from snake_statics_core.solvers import DEFAULT_SOLVER, SOLVERS

from .conftest import ROOT


def test_the_conventions_list_every_parameter_as_the_schema_states_it():
    assert markdown_table() in (ROOT / "docs" / "CONVENTIONS.md").read_text()


def test_the_estimator_takes_its_defaults_and_names_from_the_schema():
    settings = EstimatorSettings()
    assert [f.name for f in fields(EstimatorSettings)] == [p.name for p in ESTIMATOR]
    for f in fields(EstimatorSettings):
        assert getattr(settings, f.name) == default(f.name), f.name
    assert default("solver") == DEFAULT_SOLVER and all(s in PARAMETERS["solver"].description for s in SOLVERS)


def test_every_parameter_has_a_unit_or_says_what_it_counts():
    for p in ROBOT + ESTIMATOR + NODE:
        assert p.description and (p.kind in ("bool", "string", "strings", "integer", "integers") or "[" in p.description
                                  or p.name in ("tolerance", "base_orientation", "imu_rotation")), p.name
        assert (p.low is None) == (p.high is None), p.name


def test_the_conventions_list_every_rejection_key():
    """Each key the node and the replay count a message under is in docs/CONVENTIONS.md's list (the list lacked
    tensions_out_of_range once it existed)."""
    from snake_statics_core.errors import CommandRejection, Rejection
    doc = (ROOT / "docs" / "CONVENTIONS.md").read_text()
    listed = doc[doc.index("Rejection keys (the values of"):doc.index("## The node's parameters")]
    missing = [r.value for r in Rejection if f"`{r.value}`" not in listed]
    assert not missing, missing
    missing = [r.value for r in CommandRejection if f"`{r.value}`" not in doc]
    assert not missing, missing
